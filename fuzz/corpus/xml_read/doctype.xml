<?xml version="1.0"?>
<!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;&a;">]>
<root BTCPP_format="4"><BehaviorTree ID="M"><A x="&b;"/></BehaviorTree></root>