# Evaluation recordings off.
mcap: false
rrd: false
max_episodes: 12
