<?xml version="1.0"?>
<!-- Fig. 2, the tree G that refines GetData:
     data ? (((sample ? (((holding ? GetRock) -> (atBase ? GoToBase)) -> Place))
              -> (~broken ? Fix)) -> Analyse)
     Sequences are associative, so the nested binary sequences are written as
     n-ary ReactiveSequences (which fold left). -->
<root BTCPP_format="4">
  <BehaviorTree ID="G">
    <ReactiveFallback>
      <Condition ID="HasData"/>
      <ReactiveSequence>
        <ReactiveFallback>
          <Condition ID="HasSample"/>
          <ReactiveSequence>
            <ReactiveFallback>
              <Condition ID="IsHolding"/>
              <Action ID="GetRock"/>
            </ReactiveFallback>
            <ReactiveFallback>
              <Condition ID="AtBase"/>
              <Action ID="GoToBase"/>
            </ReactiveFallback>
            <Action ID="Place"/>
          </ReactiveSequence>
        </ReactiveFallback>
        <ReactiveFallback>
          <Inverter>
            <Condition ID="IsBroken"/>
          </Inverter>
          <Action ID="Fix"/>
        </ReactiveFallback>
        <Action ID="Analyse"/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>
</root>
