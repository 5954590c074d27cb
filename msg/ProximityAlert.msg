# A proximity alert entering (active) or leaving: an object of a class with a clearance came within it,
# or went beyond clearance + hysteresis (or was not seen for a while: lost).
std_msgs/Header header           # the frame that changed the state
uint16 id
string class_name
float32 distance                 # m
float32 clearance                # m
bool active                      # true: within clearance; false: cleared
bool lost                        # cleared because the object was not seen any more
