<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>
<A/>
	<B/></Sequence></BehaviorTree></root>