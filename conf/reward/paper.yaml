# Reward coefficients of the paper (section 3.2); c_v is not given there (official code: 0.8).
c_d: 10.0
c_h: 0.4
c_v: 0.8
c_o: 2.0
c_p: 2.0
c_s: 2.5
collision: -400.0
goal_bonus: 0.0
timeout_penalty: 0.0
