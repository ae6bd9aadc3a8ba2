# A strategy's suggested wheel speeds (world units per simulation step).
bool activated
float32 speed_left
float32 speed_right
