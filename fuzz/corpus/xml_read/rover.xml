<?xml version="1.0"?>
<!-- The Mars rover of Biggar & Zamani (RA-L 2020), Section VI. -->
<root BTCPP_format="4" main_tree_to_execute="MarsRoverFixed">

  <!-- Fig. 1: (lowpower -> UnfoldPanels) ? (storm -> Hibernate) ? (GetData -> SendData).
       Violates the spec: with lowpower & storm the rover unfolds its panels
       instead of hibernating, and may be damaged. -->
  <BehaviorTree ID="MarsRover">
    <ReactiveFallback>
      <ReactiveSequence>
        <IsLowPower/>
        <UnfoldPanels/>
      </ReactiveSequence>
      <ReactiveSequence>
        <IsStorm/>
        <Hibernate/>
      </ReactiveSequence>
      <ReactiveSequence>
        <GetData/>
        <SendData/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- The first two children swapped: satisfies the spec. -->
  <BehaviorTree ID="MarsRoverFixed">
    <ReactiveFallback>
      <ReactiveSequence>
        <IsStorm/>
        <Hibernate/>
      </ReactiveSequence>
      <ReactiveSequence>
        <IsLowPower/>
        <UnfoldPanels/>
      </ReactiveSequence>
      <ReactiveSequence>
        <GetData/>
        <SendData/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- The fixed tree with GetData replaced by idle = (data, false, true). -->
  <BehaviorTree ID="MarsRoverIdle">
    <ReactiveFallback>
      <ReactiveSequence>
        <IsStorm/>
        <Hibernate/>
      </ReactiveSequence>
      <ReactiveSequence>
        <IsLowPower/>
        <UnfoldPanels/>
      </ReactiveSequence>
      <ReactiveSequence>
        <Idle/>
        <SendData/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- The fixed tree with GetData replaced by the subtree G (Fig. 2), inlined
       (G has no interface contract; its refinement of GetData is the explicit
       obligation in btltl.toml). -->
  <BehaviorTree ID="MarsRoverRefined">
    <ReactiveFallback>
      <ReactiveSequence>
        <IsStorm/>
        <Hibernate/>
      </ReactiveSequence>
      <ReactiveSequence>
        <IsLowPower/>
        <UnfoldPanels/>
      </ReactiveSequence>
      <ReactiveSequence>
        <SubTree ID="G"/>
        <SendData/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>

  <TreeNodesModel>
    <Condition ID="IsLowPower"/>
    <Condition ID="IsStorm"/>
    <Action ID="UnfoldPanels"/>
    <Action ID="Hibernate"/>
    <Action ID="GetData"/>
    <Action ID="SendData"/>
    <Action ID="Idle"/>
  </TreeNodesModel>
</root>
