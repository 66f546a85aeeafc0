# The training world's hand-made training scenarios (no test episode): used to tune the static weights
# (the static_best method) without looking at the held-out episodes.
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: narrow_passage}
  - {world: paper_train, scenario: office_exit}
  - {world: paper_train, scenario: hall_crowd}
  - {world: paper_train, scenario: corridor_group}
