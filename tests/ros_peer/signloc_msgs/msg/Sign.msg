# A parsed sign (SignLoc layout): what signnav publishes on /signnav/sign.
std_msgs/Header header
SignElement[] elements
