"""Results of an evaluation: per-episode metrics (``metrics``), bootstrap and over-seed intervals
(``stats``), the tables and summary.json (``report``) and the figures (``plots``). They read episode data
only (``sfw_rl.envs.rollout.EpisodeBatch``), never a simulator."""
