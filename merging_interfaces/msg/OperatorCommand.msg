# A command an operator sent to the cell (merging-panel), recorded with its origin, whether or not it was carried out.
string PREVIEW=preview    # /plan_merge without execute
string EXECUTE=execute    # the previewed plan through /execute_merge
string STOP=stop          # a coordinated stop of whatever moves
std_msgs/Header header
string origin             # the sender: panel, client address, operator (token) or viewer
string command            # PREVIEW | EXECUTE | STOP
string detail             # what it asked for: the request in the panel's units (mm, deg), or the stopped goal
bool accepted             # false: refused before anything was sent to the cell
string outcome            # why refused, or what the cell answered
