# Published at every new action choice.
uint8 strategy        # 0 wall follower, 1 guidance
string state
