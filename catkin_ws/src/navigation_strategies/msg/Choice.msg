# Published at every new action choice.
uint8 strategy        # 0 wall follower, 1 guidance
string state
time stamp            # (sim) time of the tick that made it (bags older than this field: analysed by bag time)
