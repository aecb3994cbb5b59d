<root BTCPP_format="4">
<BehaviorTree ID="M"><A x="ÿþ"/></BehaviorTree></root>