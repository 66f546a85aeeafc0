mcap: false
rrd: false
max_episodes: 12
