# map_server map of a made-up office floor (drawn by worlds/maps/draw_office.py)
image: office.pgm
mode: trinary
resolution: 0.05
origin: [-0.5, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
