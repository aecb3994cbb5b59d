//! The catalogue of built-in node types: every control node, decorator and
//! leaf that BehaviorTree.CPP 4's factory registers (`src/bt_factory.cpp`),
//! their v3 names, and the Nav2 plugins btltl knows
//! (`nav2_behavior_tree/plugins/`). One enum per category, so that the XML
//! reader (which category a tag is), the lowering (one function per family)
//! and the simulator (one tick per type) all `match` on them exhaustively: a
//! new variant does not compile until each of them says what it does.
//! `tests::every_variant_has_its_row_in_architecture` ties each variant to
//! its row of ARCHITECTURE.md's lowering table.
//!
//! A node's *written* ID (`SequenceStar`, `LoopInt`, `Switch3`) stays in the
//! tree model (`Kind::id`): paths and reports use it. The catalogue maps it
//! to what it means.

use super::{Category, Kind};

/// A built-in control node (any number of children).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Control {
    ReactiveSequence,
    ReactiveFallback,
    Sequence,
    Fallback,
    /// Also v3's `SequenceStar`.
    SequenceWithMemory,
    AsyncSequence,
    AsyncFallback,
    Parallel,
    ParallelAll,
    IfThenElse,
    WhileDoElse,
    /// `Switch2` .. `Switch6`: the number of cases is in the name.
    Switch,
    ManualSelector,
    /// Nav2.
    PipelineSequence,
    /// Nav2.
    RoundRobin,
    /// Nav2.
    RecoveryNode,
}

/// A built-in decorator (one child).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Decorator {
    Inverter,
    ForceSuccess,
    ForceFailure,
    KeepRunningUntilFailure,
    /// Also `RetryUntilSuccesful`, the misspelling BT.CPP still registers.
    RetryUntilSuccessful,
    Repeat,
    Timeout,
    Delay,
    RunOnce,
    Precondition,
    /// `LoopInt`, `LoopBool`, `LoopDouble`, `LoopString`.
    Loop,
    SkipUnlessUpdated,
    WaitValueUpdate,
    /// Deprecated in BT.CPP 4 in favour of `Loop*`.
    ConsumeQueue,
    /// v3's `BlackboardCheckInt`, `...Double`, `...String`, `...Bool`.
    BlackboardCheck,
    /// Nav2.
    RateController,
    /// Nav2.
    DistanceController,
    /// Nav2.
    SpeedController,
    /// Nav2.
    GoalUpdatedController,
    /// Nav2.
    SingleTrigger,
    /// Nav2.
    PathLongerOnApproach,
    /// Nav2.
    GoalUpdater,
}

/// A built-in leaf.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Leaf {
    AlwaysSuccess,
    AlwaysFailure,
    Script,
    ScriptCondition,
    SetBlackboard,
    UnsetBlackboard,
    WasEntryUpdated,
    Sleep,
}

/// Any built-in node type.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Builtin {
    Control(Control),
    Decorator(Decorator),
    Leaf(Leaf),
}

impl Control {
    pub const ALL: &'static [Control] = &[
        Control::ReactiveSequence,
        Control::ReactiveFallback,
        Control::Sequence,
        Control::Fallback,
        Control::SequenceWithMemory,
        Control::AsyncSequence,
        Control::AsyncFallback,
        Control::Parallel,
        Control::ParallelAll,
        Control::IfThenElse,
        Control::WhileDoElse,
        Control::Switch,
        Control::ManualSelector,
        Control::PipelineSequence,
        Control::RoundRobin,
        Control::RecoveryNode,
    ];

    /// The IDs it is written as, the current one first.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Control::ReactiveSequence => &["ReactiveSequence"],
            Control::ReactiveFallback => &["ReactiveFallback"],
            Control::Sequence => &["Sequence"],
            Control::Fallback => &["Fallback"],
            Control::SequenceWithMemory => &["SequenceWithMemory", "SequenceStar"],
            Control::AsyncSequence => &["AsyncSequence"],
            Control::AsyncFallback => &["AsyncFallback"],
            Control::Parallel => &["Parallel"],
            Control::ParallelAll => &["ParallelAll"],
            Control::IfThenElse => &["IfThenElse"],
            Control::WhileDoElse => &["WhileDoElse"],
            Control::Switch => &["Switch2", "Switch3", "Switch4", "Switch5", "Switch6"],
            Control::ManualSelector => &["ManualSelector"],
            Control::PipelineSequence => &["PipelineSequence"],
            Control::RoundRobin => &["RoundRobin"],
            Control::RecoveryNode => &["RecoveryNode"],
        }
    }

    /// The source file whose `tick()` and `halt()` the lowering follows.
    pub fn source(self) -> &'static str {
        match self {
            Control::ReactiveSequence => "BehaviorTree.CPP src/controls/reactive_sequence.cpp",
            Control::ReactiveFallback => "BehaviorTree.CPP src/controls/reactive_fallback.cpp",
            Control::Sequence | Control::AsyncSequence => {
                "BehaviorTree.CPP src/controls/sequence_node.cpp"
            }
            Control::Fallback | Control::AsyncFallback => {
                "BehaviorTree.CPP src/controls/fallback_node.cpp"
            }
            Control::SequenceWithMemory => {
                "BehaviorTree.CPP src/controls/sequence_with_memory_node.cpp"
            }
            Control::Parallel => "BehaviorTree.CPP src/controls/parallel_node.cpp",
            Control::ParallelAll => "BehaviorTree.CPP src/controls/parallel_all_node.cpp",
            Control::IfThenElse => "BehaviorTree.CPP src/controls/if_then_else_node.cpp",
            Control::WhileDoElse => "BehaviorTree.CPP src/controls/while_do_else_node.cpp",
            Control::Switch => "BehaviorTree.CPP include/behaviortree_cpp/controls/switch_node.h",
            Control::ManualSelector => "BehaviorTree.CPP src/controls/manual_node.cpp",
            Control::PipelineSequence => {
                "navigation2 nav2_behavior_tree/plugins/control/pipeline_sequence.cpp"
            }
            Control::RoundRobin => {
                "navigation2 nav2_behavior_tree/plugins/control/round_robin_node.cpp"
            }
            Control::RecoveryNode => {
                "navigation2 nav2_behavior_tree/plugins/control/recovery_node.cpp"
            }
        }
    }

    /// Whether it emits the wake-up signal (BT.CPP 4: after a child that was
    /// IDLE completed synchronously, `emitWakeUpSignal()`), so that
    /// `Tree::tickOnce()` ticks the root again within the instant.
    pub fn wakes(self) -> bool {
        match self {
            Control::SequenceWithMemory | Control::AsyncSequence | Control::AsyncFallback => true,
            Control::ReactiveSequence
            | Control::ReactiveFallback
            | Control::Sequence
            | Control::Fallback
            | Control::Parallel
            | Control::ParallelAll
            | Control::IfThenElse
            | Control::WhileDoElse
            | Control::Switch
            | Control::ManualSelector
            | Control::PipelineSequence
            | Control::RoundRobin
            | Control::RecoveryNode => false,
        }
    }

    /// Whether its lowering, in general, does not say exactly when its
    /// children are ticked (so a child's tick proposition would not be its
    /// physical tick, and the subtree keeps per-instant abstractions): the
    /// wake-up RUNNING comes after a child was ticked; a Parallel's early
    /// `@fail`, an `IfThenElse`'s recalled condition and a `WhileDoElse`
    /// without an else branch answer without the composition ticking the
    /// children they did tick; a `ManualSelector` leaves a RUNNING child
    /// unticked without halting it. `RecoveryNode`, `RoundRobin`,
    /// `IfThenElse`, `SequenceWithMemory` and the `Async*` are loose only
    /// where they are not lowered exactly, and a `ParallelAll` only where a
    /// child may answer SKIPPED (`lower` decides).
    pub fn loose_ticks(self) -> bool {
        match self {
            Control::SequenceWithMemory
            | Control::AsyncSequence
            | Control::AsyncFallback
            | Control::Parallel
            | Control::IfThenElse
            | Control::WhileDoElse
            | Control::ManualSelector
            | Control::RoundRobin
            | Control::RecoveryNode => true,
            Control::ReactiveSequence
            | Control::ReactiveFallback
            | Control::Sequence
            | Control::Fallback
            | Control::Switch
            | Control::ParallelAll
            | Control::PipelineSequence => false,
        }
    }
}

impl Decorator {
    pub const ALL: &'static [Decorator] = &[
        Decorator::Inverter,
        Decorator::ForceSuccess,
        Decorator::ForceFailure,
        Decorator::KeepRunningUntilFailure,
        Decorator::RetryUntilSuccessful,
        Decorator::Repeat,
        Decorator::Timeout,
        Decorator::Delay,
        Decorator::RunOnce,
        Decorator::Precondition,
        Decorator::Loop,
        Decorator::SkipUnlessUpdated,
        Decorator::WaitValueUpdate,
        Decorator::ConsumeQueue,
        Decorator::BlackboardCheck,
        Decorator::RateController,
        Decorator::DistanceController,
        Decorator::SpeedController,
        Decorator::GoalUpdatedController,
        Decorator::SingleTrigger,
        Decorator::PathLongerOnApproach,
        Decorator::GoalUpdater,
    ];

    /// The IDs it is written as, the current one first.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Decorator::Inverter => &["Inverter"],
            Decorator::ForceSuccess => &["ForceSuccess"],
            Decorator::ForceFailure => &["ForceFailure"],
            Decorator::KeepRunningUntilFailure => &["KeepRunningUntilFailure"],
            Decorator::RetryUntilSuccessful => &["RetryUntilSuccessful", "RetryUntilSuccesful"],
            Decorator::Repeat => &["Repeat"],
            Decorator::Timeout => &["Timeout"],
            Decorator::Delay => &["Delay"],
            Decorator::RunOnce => &["RunOnce"],
            Decorator::Precondition => &["Precondition"],
            Decorator::Loop => &["LoopInt", "LoopBool", "LoopDouble", "LoopString"],
            Decorator::SkipUnlessUpdated => &["SkipUnlessUpdated"],
            Decorator::WaitValueUpdate => &["WaitValueUpdate"],
            Decorator::ConsumeQueue => &["ConsumeQueue"],
            Decorator::BlackboardCheck => &[
                "BlackboardCheckInt",
                "BlackboardCheckDouble",
                "BlackboardCheckString",
                "BlackboardCheckBool",
            ],
            Decorator::RateController => &["RateController"],
            Decorator::DistanceController => &["DistanceController"],
            Decorator::SpeedController => &["SpeedController"],
            Decorator::GoalUpdatedController => &["GoalUpdatedController"],
            Decorator::SingleTrigger => &["SingleTrigger"],
            Decorator::PathLongerOnApproach => &["PathLongerOnApproach"],
            Decorator::GoalUpdater => &["GoalUpdater"],
        }
    }

    /// The source file the lowering follows.
    pub fn source(self) -> &'static str {
        match self {
            Decorator::Inverter => "BehaviorTree.CPP src/decorators/inverter_node.cpp",
            Decorator::ForceSuccess => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/force_success_node.h"
            }
            Decorator::ForceFailure => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/force_failure_node.h"
            }
            Decorator::KeepRunningUntilFailure => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/keep_running_until_failure_node.h"
            }
            Decorator::RetryUntilSuccessful => "BehaviorTree.CPP src/decorators/retry_node.cpp",
            Decorator::Repeat => "BehaviorTree.CPP src/decorators/repeat_node.cpp",
            Decorator::Timeout => "BehaviorTree.CPP src/decorators/timeout_node.cpp",
            Decorator::Delay => "BehaviorTree.CPP src/decorators/delay_node.cpp",
            Decorator::RunOnce => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/run_once_node.h"
            }
            Decorator::Precondition => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/script_precondition.h"
            }
            Decorator::Loop => "BehaviorTree.CPP include/behaviortree_cpp/decorators/loop_node.h",
            Decorator::SkipUnlessUpdated | Decorator::WaitValueUpdate => {
                "BehaviorTree.CPP src/decorators/updated_decorator.cpp"
            }
            Decorator::ConsumeQueue => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/consume_queue.h"
            }
            Decorator::BlackboardCheck => {
                "BehaviorTree.CPP include/behaviortree_cpp/decorators/blackboard_precondition.h"
            }
            Decorator::RateController => {
                "navigation2 nav2_behavior_tree/plugins/decorator/rate_controller.cpp"
            }
            Decorator::DistanceController => {
                "navigation2 nav2_behavior_tree/plugins/decorator/distance_controller.cpp"
            }
            Decorator::SpeedController => {
                "navigation2 nav2_behavior_tree/plugins/decorator/speed_controller.cpp"
            }
            Decorator::GoalUpdatedController => {
                "navigation2 nav2_behavior_tree/plugins/decorator/goal_updated_controller.cpp"
            }
            Decorator::SingleTrigger => {
                "navigation2 nav2_behavior_tree/plugins/decorator/single_trigger.cpp"
            }
            Decorator::PathLongerOnApproach => {
                "navigation2 nav2_behavior_tree/plugins/decorator/path_longer_on_approach.cpp"
            }
            Decorator::GoalUpdater => {
                "navigation2 nav2_behavior_tree/plugins/decorator/goal_updater_node.cpp"
            }
        }
    }

    /// Whether it emits the wake-up signal (`retry_node.cpp`,
    /// `repeat_node.cpp`: after a child that was IDLE completed and the
    /// loop goes on; `Timeout`, `Delay`: when their timer fires).
    pub fn wakes(self) -> bool {
        match self {
            // (The timers of Timeout and Delay emit it when they fire,
            // `timeout_node.h`, `delay_node.cpp`.)
            Decorator::RetryUntilSuccessful
            | Decorator::Repeat
            | Decorator::Timeout
            | Decorator::Delay => true,
            Decorator::Inverter
            | Decorator::ForceSuccess
            | Decorator::ForceFailure
            | Decorator::KeepRunningUntilFailure
            | Decorator::RunOnce
            | Decorator::Precondition
            | Decorator::Loop
            | Decorator::SkipUnlessUpdated
            | Decorator::WaitValueUpdate
            | Decorator::ConsumeQueue
            | Decorator::BlackboardCheck
            | Decorator::RateController
            | Decorator::DistanceController
            | Decorator::SpeedController
            | Decorator::GoalUpdatedController
            | Decorator::SingleTrigger
            | Decorator::PathLongerOnApproach
            | Decorator::GoalUpdater => false,
        }
    }

    /// Whether its lowering does not say exactly when its child is ticked:
    /// `RetryUntilSuccessful`, `Repeat` (unless lowered exactly,
    /// `lower::retry`) and `ConsumeQueue` loop over a child that completed; `SkipUnlessUpdated` and `WaitValueUpdate` do not halt
    /// a RUNNING child when they are halted (`EntryUpdatedDecorator::halt`
    /// only clears its flag), so the child resumes later; the Nav2
    /// decorators whose code was not examined, and v3's `BlackboardCheck*`,
    /// may leave a RUNNING child unticked.
    pub fn loose_ticks(self) -> bool {
        match self {
            Decorator::RetryUntilSuccessful
            | Decorator::Repeat
            | Decorator::ConsumeQueue
            | Decorator::SkipUnlessUpdated
            | Decorator::WaitValueUpdate
            | Decorator::BlackboardCheck
            | Decorator::DistanceController
            | Decorator::SpeedController
            | Decorator::GoalUpdatedController
            | Decorator::SingleTrigger
            | Decorator::PathLongerOnApproach => true,
            Decorator::Inverter
            | Decorator::ForceSuccess
            | Decorator::ForceFailure
            | Decorator::KeepRunningUntilFailure
            | Decorator::Timeout
            | Decorator::Delay
            | Decorator::RunOnce
            | Decorator::Precondition
            | Decorator::Loop
            | Decorator::RateController
            | Decorator::GoalUpdater => false,
        }
    }
}

impl Leaf {
    pub const ALL: &'static [Leaf] = &[
        Leaf::AlwaysSuccess,
        Leaf::AlwaysFailure,
        Leaf::Script,
        Leaf::ScriptCondition,
        Leaf::SetBlackboard,
        Leaf::UnsetBlackboard,
        Leaf::WasEntryUpdated,
        Leaf::Sleep,
    ];

    /// The IDs it is written as.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Leaf::AlwaysSuccess => &["AlwaysSuccess"],
            Leaf::AlwaysFailure => &["AlwaysFailure"],
            Leaf::Script => &["Script"],
            Leaf::ScriptCondition => &["ScriptCondition"],
            Leaf::SetBlackboard => &["SetBlackboard"],
            Leaf::UnsetBlackboard => &["UnsetBlackboard"],
            Leaf::WasEntryUpdated => &["WasEntryUpdated"],
            Leaf::Sleep => &["Sleep"],
        }
    }

    /// The source file the lowering follows.
    pub fn source(self) -> &'static str {
        match self {
            Leaf::AlwaysSuccess | Leaf::AlwaysFailure => {
                "BehaviorTree.CPP include/behaviortree_cpp/actions/always_success_node.h"
            }
            Leaf::Script => "BehaviorTree.CPP include/behaviortree_cpp/actions/script_node.h",
            Leaf::ScriptCondition => {
                "BehaviorTree.CPP include/behaviortree_cpp/actions/script_condition.h"
            }
            Leaf::SetBlackboard => {
                "BehaviorTree.CPP include/behaviortree_cpp/actions/set_blackboard_node.h"
            }
            Leaf::UnsetBlackboard => {
                "BehaviorTree.CPP include/behaviortree_cpp/actions/unset_blackboard_node.h"
            }
            Leaf::WasEntryUpdated => "BehaviorTree.CPP src/actions/updated_action.cpp",
            Leaf::Sleep => "BehaviorTree.CPP src/actions/sleep_node.cpp",
        }
    }

    /// Whether it never returns RUNNING: a synchronous action or a
    /// condition (`Sleep` is the asynchronous one).
    pub fn synchronous(self) -> bool {
        match self {
            Leaf::AlwaysSuccess
            | Leaf::AlwaysFailure
            | Leaf::Script
            | Leaf::ScriptCondition
            | Leaf::SetBlackboard
            | Leaf::UnsetBlackboard
            | Leaf::WasEntryUpdated => true,
            Leaf::Sleep => false,
        }
    }
}

impl Builtin {
    /// Every built-in node type.
    pub fn all() -> impl Iterator<Item = Builtin> {
        let controls = Control::ALL.iter().map(|&c| Builtin::Control(c));
        let decorators = Decorator::ALL.iter().map(|&d| Builtin::Decorator(d));
        let leaves = Leaf::ALL.iter().map(|&l| Builtin::Leaf(l));
        controls.chain(decorators).chain(leaves)
    }

    /// The built-in written `id`, if it is one (case-sensitive, as
    /// BehaviorTree.CPP's factory).
    pub fn from_id(id: &str) -> Option<Builtin> {
        Builtin::all().find(|b| b.names().contains(&id))
    }

    /// The IDs it is written as, the current one first.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Builtin::Control(c) => c.names(),
            Builtin::Decorator(d) => d.names(),
            Builtin::Leaf(l) => l.names(),
        }
    }

    /// The source file the lowering follows.
    pub fn source(self) -> &'static str {
        match self {
            Builtin::Control(c) => c.source(),
            Builtin::Decorator(d) => d.source(),
            Builtin::Leaf(l) => l.source(),
        }
    }

    /// What the XML reader makes of it.
    pub fn category(self) -> Category {
        match self {
            Builtin::Control(_) => Category::Control,
            Builtin::Decorator(_) => Category::Decorator,
            Builtin::Leaf(Leaf::ScriptCondition | Leaf::WasEntryUpdated) => Category::Condition,
            Builtin::Leaf(_) => Category::Action,
        }
    }

    /// Whether it emits the wake-up signal.
    pub fn wakes(self) -> bool {
        match self {
            Builtin::Control(c) => c.wakes(),
            Builtin::Decorator(d) => d.wakes(),
            // `sleep_node.cpp`: its timer emits it.
            Builtin::Leaf(Leaf::Sleep) => true,
            Builtin::Leaf(_) => false,
        }
    }
}

impl Kind {
    /// The built-in node type this node is, if any.
    pub fn builtin(&self) -> Option<Builtin> {
        let control = |c| Some(Builtin::Control(c));
        let decorator = |d| Some(Builtin::Decorator(d));
        match self {
            Kind::ReactiveSequence => control(Control::ReactiveSequence),
            Kind::ReactiveFallback => control(Control::ReactiveFallback),
            Kind::Sequence => control(Control::Sequence),
            Kind::Fallback => control(Control::Fallback),
            Kind::Parallel { .. } => control(Control::Parallel),
            Kind::Inverter => decorator(Decorator::Inverter),
            Kind::ForceSuccess => decorator(Decorator::ForceSuccess),
            Kind::ForceFailure => decorator(Decorator::ForceFailure),
            Kind::KeepRunningUntilFailure => decorator(Decorator::KeepRunningUntilFailure),
            Kind::SubTree { .. } => None,
            Kind::Control { id } => match Builtin::from_id(id) {
                Some(b @ Builtin::Control(_)) => Some(b),
                _ => None,
            },
            Kind::Decorator { id } => match Builtin::from_id(id) {
                Some(b @ Builtin::Decorator(_)) => Some(b),
                _ => None,
            },
            Kind::Leaf { id, .. } => match Builtin::from_id(id) {
                Some(b @ Builtin::Leaf(_)) => Some(b),
                _ => None,
            },
        }
    }

    /// The built-in control node this node is, if any.
    pub fn control(&self) -> Option<Control> {
        match self.builtin() {
            Some(Builtin::Control(c)) => Some(c),
            _ => None,
        }
    }

    /// The built-in decorator this node is, if any.
    pub fn decorator(&self) -> Option<Decorator> {
        match self.builtin() {
            Some(Builtin::Decorator(d)) => Some(d),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_belongs_to_one_variant() {
        let mut seen = std::collections::BTreeMap::new();
        for b in Builtin::all() {
            assert!(!b.names().is_empty(), "{b:?} has no name");
            for name in b.names() {
                assert_eq!(seen.insert(*name, b), None, "{name} is named twice");
                assert_eq!(Builtin::from_id(name), Some(b));
            }
        }
        assert_eq!(Builtin::from_id("sequence"), None, "case-sensitive");
    }

    /// ARCHITECTURE.md's lowering table (the first cell of each row names
    /// node types in backquotes) lists every variant under one of its
    /// names, and names no node type that is not a variant (besides
    /// `SubTree`, the pre-condition attributes and the leaf rows' `ID`).
    #[test]
    fn every_variant_has_its_row_in_architecture() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/ARCHITECTURE.md"))
            .expect("ARCHITECTURE.md");
        let table = text
            .split("| node type | BT.CPP semantics (one tick) | lowering | why sound |")
            .nth(1)
            .expect("the lowering table");
        let mut named = std::collections::BTreeSet::new();
        for row in table.lines().skip(1).take_while(|l| l.starts_with('|')) {
            let first = row.split('|').nth(1).unwrap_or("");
            for (k, part) in first.split('`').enumerate() {
                // (Node IDs start with a capital; attributes such as
                // `number_of_retries` do not.)
                let word = part.trim();
                let id_like = word.starts_with(|c: char| c.is_ascii_uppercase() || c == '_');
                if k % 2 == 1 && id_like {
                    named.insert(word.to_string());
                }
            }
        }
        for b in Builtin::all() {
            assert!(
                b.names().iter().any(|n| named.contains(*n)),
                "{b:?} ({}) has no row in ARCHITECTURE.md's lowering table",
                b.names()[0]
            );
        }
        for name in &named {
            let structural = matches!(
                name.as_str(),
                "SubTree" | "ID" | "_successIf" | "_failureIf" | "_skipIf" | "_while"
            );
            assert!(
                structural || Builtin::from_id(name).is_some(),
                "ARCHITECTURE.md's lowering table names `{name}`, which the catalogue does not know"
            );
        }
    }
}
