# No suite: evaluate the scenarios selected by the `scenario` group.
name: custom
entries: []
plot_episodes: []
