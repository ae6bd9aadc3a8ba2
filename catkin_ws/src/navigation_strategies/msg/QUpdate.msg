# Published at every Q-value update.
string state          # S(t-dt)
uint8 action          # 0 wall follower, 1 guidance
float64 reward
string next_state     # S(t)
float64 delta         # prediction error
float64 value         # Q(state, action) after the update
time stamp            # (sim) time of the tick that made it (bags older than this field: analysed by bag time)
