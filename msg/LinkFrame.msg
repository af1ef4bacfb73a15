# Synchronized mode: everything one station's controllers sent the other station in answer to
# the states of one tick, carried as one message so that the receiving plant knows when that
# tick is complete (StationPlant, sync:=true). Per side (index 0 left, 1 right), the newest
# message of each stream; a stream's *_valid is false when nothing was sent on that tick.
# operator -> avatar frames carry pose and glove, avatar -> operator frames feedback and brakes.
uint64 tick                        # the sender's tick these messages answer
bool[2] pose_valid
HandPoseCommand[2] pose
bool[2] glove_valid
GloveState[2] glove
bool[2] feedback_valid
AvatarFeedback[2] feedback
bool[2] brakes_valid
FingerBrakes[2] brakes
