"""Fixtures and references for the tests and the benchmarks (``python -m sfw_rl.bench``), not used by the apps.

They used to live inside the production packages (``sfw_rl.planner``, ``sfw_rl.record``) although only tests
and benchmarks import them; here they are kept apart, so the apps never import test code and a reader of
``sfw_rl/planner/`` sees only the planner.

- :mod:`~sfw_rl.testing.planner_inputs`: random valid planner states and weights of the default world;
- :mod:`~sfw_rl.testing.reference_planner`: the scalar reference of the SFW planner (plain loops, ``math``);
- :mod:`~sfw_rl.testing.closed_loop`: ``drive``, the planner in closed loop on the simulator without the RL env;
- :mod:`~sfw_rl.testing.episodes`: ``synthetic_episode``, a plausible recorded episode without a simulator.
"""
