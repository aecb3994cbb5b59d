//! Decorators, one function per family of the catalogue
//! ([`crate::tree::catalogue::Decorator`]): the combinational ones exactly
//! (SEMANTICS.md's rows), `Loop*` over the child's SUCCESS made RUNNING,
//! and the rest as a `Recall` of what the node may answer without ticking
//! its child (a timer, a period, a script, the blackboard). Each cites the
//! source file it follows ([`Decorator::source`]).

use super::retry::{self, Count};
use super::{Children, Lowerer, Made, Origin, pipelined, state, tick_name};
use crate::behavior::composition::{Operator, PartId, Recall};
use crate::source::InputErrors;
use crate::tree::catalogue::Decorator;
use crate::tree::{NodeId, Tree};

/// What a decorator may answer without ticking its child, as a `Recall`.
enum Answer {
    /// A constant (SUCCESS, FAILURE, RUNNING with guarantee `true`).
    Fixed(Recall),
    /// SUCCESS or FAILURE, freely (`@suffix.s`).
    Outcome,
    /// Anything (`@suffix.s`, `@suffix.f`; RUNNING with guarantee `true`).
    Any,
}

/// A decorator's row: its fresh guard `@suffix`, what it answers then,
/// whether it may answer SKIPPED, and the note.
struct Answers {
    suffix: &'static str,
    answer: Answer,
    skips: bool,
    how: &'static str,
}

impl Lowerer<'_> {
    /// The decorator `d` at `node` over its lowered child; `counted`: the
    /// exact plan of a Retry/Repeat ([`Lowerer::counted_plan`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn decorator(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        d: Decorator,
        kids: Children,
        counted: Option<(Count, super::retick::Rule)>,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        if kids.len() != 1 {
            return Err(self.arity(tree, node, path, "exactly one child", kids.len()));
        }
        let skip = kids.skips[0];
        let n = tree.node(node);
        let running = Answer::Fixed(Recall::Running);
        let (suffix, answer, skips, how): (&str, Answer, bool, &str) = match d {
            Decorator::Inverter => {
                return self.combinational(tree, node, path, Operator::Negation, kids, skip);
            }
            Decorator::ForceSuccess => {
                return self.combinational(tree, node, path, Operator::ForceSuccess, kids, skip);
            }
            Decorator::ForceFailure => {
                return self.combinational(tree, node, path, Operator::ForceFailure, kids, skip);
            }
            Decorator::KeepRunningUntilFailure => {
                return self.combinational(
                    tree,
                    node,
                    path,
                    Operator::KeepRunningUntilFailure,
                    kids,
                    skip,
                );
            }
            // Nav2's GoalUpdater writes the goal and returns its child's
            // status (`goal_updater_node.cpp`).
            Decorator::GoalUpdater => {
                return self.combinational(tree, node, path, Operator::Identity, kids, skip);
            }
            Decorator::Loop => return self.loop_node(tree, node, path, kids, fresh),
            Decorator::RetryUntilSuccessful | Decorator::Repeat => {
                if let Some(count) = counted {
                    let child = kids.parts[0];
                    let p = self.exact_counted(tree, node, path.to_string(), child, d, count);
                    return Ok(Made::plain(p, false));
                }
                let retry = d == Decorator::RetryUntilSuccessful;
                match retry::count(tree, node, d) {
                    // `do_loop` is false from the start: the looping result,
                    // the child never ticked.
                    Count::Never => {
                        let recall = if retry {
                            Recall::Failure
                        } else {
                            Recall::Success
                        };
                        let op = Operator::Recall {
                            guard: crate::ltl::TRUE,
                            recall,
                        };
                        return self.combinational(tree, node, path, op, kids, false);
                    }
                    // Read from the blackboard at every tick: it may be
                    // below 1, and the node then answers without ticking.
                    Count::Other => (
                        "wait",
                        Answer::Any,
                        false,
                        if retry {
                            "re-ticks its child within a tick, as often as a count read from the \
                             blackboard allows: returns the child's last result, or RUNNING with \
                             no child running (guarantee true), or FAILURE without ticking it \
                             (@wait.s, @wait.f)"
                        } else {
                            "counts the child's successes up to a count read from the blackboard: \
                             returns the child's last result, or RUNNING with no child running \
                             (guarantee true), or SUCCESS without ticking it (@wait.s, @wait.f)"
                        },
                    ),
                    Count::Unbounded | Count::Bounded(_) if retry => (
                        "wait",
                        running,
                        false,
                        "re-ticks its child within a tick: returns the child's last result, or \
                         RUNNING with no child running (@wait, guarantee true)",
                    ),
                    Count::Unbounded | Count::Bounded(_) => (
                        "wait",
                        running,
                        false,
                        "counts the child's successes: returns the child's last result, or \
                         RUNNING with no child running (@wait, guarantee true)",
                    ),
                }
            }
            Decorator::Delay => (
                "wait",
                running,
                false,
                "waits before ticking the child: RUNNING with no child running (@wait, \
                 guarantee true), then the child's result",
            ),
            Decorator::Timeout => (
                "timeout",
                Answer::Fixed(Recall::Failure),
                false,
                "a timer may halt the child and return FAILURE (@timeout)",
            ),
            Decorator::Precondition => match n.attribute("else").map(str::trim) {
                None | Some("FAILURE") => (
                    "else",
                    Answer::Fixed(Recall::Failure),
                    false,
                    "its script (not modelled) may return FAILURE instead (@else)",
                ),
                Some("SUCCESS") => (
                    "else",
                    Answer::Fixed(Recall::Success),
                    false,
                    "its script (not modelled) may return SUCCESS instead (@else)",
                ),
                Some("RUNNING") => (
                    "else",
                    running,
                    false,
                    "its script (not modelled) may return RUNNING instead (@else, guarantee \
                     true)",
                ),
                Some(_) => (
                    "else",
                    Answer::Outcome,
                    true,
                    "its script (not modelled) may return its `else` status instead (@else)",
                ),
            },
            Decorator::RunOnce => (
                "once",
                Answer::Outcome,
                n.attribute("then_skip").map(str::trim) != Some("false"),
                "after its child completed, returns the remembered result or SKIPPED without \
                 ticking it (@once)",
            ),
            Decorator::SkipUnlessUpdated => (
                "stale",
                Answer::Outcome,
                true,
                "unless its blackboard entry was updated (not modelled) or its child is \
                 running, returns SKIPPED without ticking the child (@stale)",
            ),
            Decorator::WaitValueUpdate => (
                "stale",
                running,
                false,
                "unless its blackboard entry was updated (not modelled) or its child is \
                 running, returns RUNNING without ticking the child (@stale, guarantee true)",
            ),
            Decorator::ConsumeQueue => (
                "empty",
                Answer::Fixed(Recall::Success),
                false,
                "ticks its child once per queue element within a tick: the child's last \
                 result, or SUCCESS when the queue is empty (@empty)",
            ),
            Decorator::RateController => (
                "hold",
                running,
                false,
                "between periods answers RUNNING (Nav2's `return status()`) without ticking \
                 its child (@hold, guarantee true)",
            ),
            Decorator::BlackboardCheck
            | Decorator::DistanceController
            | Decorator::SpeedController
            | Decorator::GoalUpdatedController
            | Decorator::SingleTrigger
            | Decorator::PathLongerOnApproach => (
                "hold",
                Answer::Any,
                false,
                "may answer any status without ticking its child (period, distance, speed, \
                 trigger or blackboard state not modelled; @hold, guarantee true)",
            ),
        };
        let answers = Answers {
            suffix,
            answer,
            skips,
            how,
        };
        self.answers(tree, node, path, d, kids, answers, fresh)
    }

    /// `LoopInt`/`LoopBool`/`LoopDouble`/`LoopString` (`loop_node.h`): when
    /// the queue is empty and the child is not running, returns `if_empty`
    /// (SUCCESS by default, FAILURE or SKIPPED) without ticking it;
    /// otherwise ticks the child and returns FAILURE on its FAILURE and
    /// RUNNING on anything else (its SUCCESS pops the next element). So the
    /// node is `Recall[@empty → if_empty](KeepRunningUntilFailure(child))`,
    /// the queue's emptiness a fresh choice.
    fn loop_node(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let n = tree.node(node);
        let name = format!("{path}@empty");
        let (answer, word, skips) = match n.attribute("if_empty").map(str::trim) {
            None | Some("SUCCESS") => (Answer::Fixed(Recall::Success), "SUCCESS", false),
            Some("FAILURE") => (Answer::Fixed(Recall::Failure), "FAILURE", false),
            Some("SKIPPED") => (Answer::Outcome, "SKIPPED", true),
            // (A blackboard status: anything.)
            Some(_) => (Answer::Any, "its `if_empty` status", true),
        };
        let looped = self
            .composition
            .apply(
                self.store,
                Operator::KeepRunningUntilFailure,
                vec![kids.parts[0]],
            )
            .expect("one child");
        let at = format!("{path}@loop");
        self.record(tree, node, at, Origin::Synthetic, looped);
        let recall = self.answer(&name, answer, fresh);
        let guard = self.store.ap(&name);
        let p = self
            .composition
            .apply(self.store, Operator::Recall { guard, recall }, vec![looped])
            .expect("one child");
        let origin = Origin::Abstracted { how: "loop" };
        self.record(tree, node, path.to_string(), origin, p);
        fresh.push(name);
        let how = format!(
            "the queue may be empty at any tick (@empty): then {word} without ticking the \
             child; otherwise the child's FAILURE, or RUNNING (its SUCCESS takes the next \
             element)"
        );
        Ok(Made::noted(p, skips || kids.skips[0], how))
    }

    /// A decorator that may answer without ticking its child:
    /// `Recall[@suffix → answer](child)`.
    #[allow(clippy::too_many_arguments)]
    fn answers(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        d: Decorator,
        kids: Children,
        answers: Answers,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let Answers {
            suffix,
            answer,
            mut skips,
            how,
        } = answers;
        let name = format!("{path}@{suffix}");
        let recall = self.answer(&name, answer, fresh);
        let mut guard = self.store.ap(&name);
        fresh.push(name);
        let mut how = how.to_string();
        if d == Decorator::RateController && pipelined(tree, node) {
            // Holding needs a status other than IDLE, which the
            // PipelineSequence clears whenever it completes or halts; so the
            // controller succeeded or held before and the pipeline has moved
            // past it: it holds only when its `@pipe` is true (and its
            // RUNNING counts as done).
            let pipe = self.store.ap(&format!("{path}@pipe"));
            guard = self.store.and([guard, pipe]);
            how.push_str("; under a PipelineSequence, only when its @pipe holds");
        }
        let child = kids.parts[0];
        let p = self
            .composition
            .apply(self.store, Operator::Recall { guard, recall }, kids.parts)
            .expect("one child");
        if d == Decorator::RunOnce && self.exact_here() {
            self.exact_run_once(tree, node, path.to_string(), p, child, recall);
            return Ok(Made::plain(p, skips || kids.skips[0]));
        }
        let origin = Origin::Abstracted { how: "decorator" };
        self.record(tree, node, path.to_string(), origin, p);
        if d == Decorator::RateController && !self.multi_pass {
            // At the first instant every node is IDLE, and an IDLE
            // RateController ticks its child (`first_time_`,
            // `rate_controller.cpp`); so does one that its parent reset
            // before ticking it again within the instant.
            let hold = self.store.ap(&format!("{path}@hold"));
            let not_yet = self.store.not(hold);
            self.composition.constrain(self.store, p, not_yet);
            how.push_str("; never at the first instant");
        }
        skips |= kids.skips[0];
        Ok(Made::noted(p, skips, how))
    }

    /// BehaviorTree.CPP 4's `RunOnce`, exactly, over the composition `p` =
    /// `Recall[@once → @once.s](child)`.
    ///
    /// `already_ticked_` is `@once`, `returned_status_ == SUCCESS` is
    /// `@once.s` (`run_once_node.h`): once set, the node answers
    /// `returned_status_` (or SKIPPED, `then_skip`) without ticking the
    /// child; before, it ticks the child and, when the child completes, sets
    /// both. Nothing resets them (no `halt()` of its own):
    /// `X once <-> once | tick & (Cs | Cf)`,
    /// `X once.s <-> once ? once.s : tick & Cs`.
    fn exact_run_once(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        child: PartId,
        recall: Recall,
    ) {
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "run once" },
            p,
        );
        let once = self.store.ap(&format!("{path}@once"));
        let success = match recall {
            Recall::Outcome { success } => success,
            _ => self.store.ap(&format!("{path}@once.s")),
        };
        let tick = self.store.ap(&tick_name(&path));
        let c = self.composition.part(child).behavior;
        let completed = self.store.or([c.success, c.failure]);
        let now = self.store.and2(tick, completed);
        let mut once_next = self.store.or2(once, now);
        if state::mutant(state::Mutant::RunOnceForgetsUnticked) {
            once_next = self.store.and2(tick, once_next);
        }
        let succeeded = self.store.and2(tick, c.success);
        let success_next = state::ite(self.store, once, success, succeeded);
        let transitions = vec![(once, once_next), (success, success_next)];
        self.exact_node(
            path.clone(),
            "RunOnce",
            "whether the child completed once, and its result (@once, @once.s); never \
                  reset"
                .to_string(),
            vec![format!("{path}@once"), format!("{path}@once.s")],
            p,
            transitions,
        );
    }

    /// The `Recall` for `answer`, with its fresh outcome propositions
    /// (`name.s`, `name.f`) pushed to `fresh`.
    fn answer(&mut self, name: &str, answer: Answer, fresh: &mut Vec<String>) -> Recall {
        match answer {
            Answer::Fixed(recall) => recall,
            Answer::Outcome => {
                let s_name = format!("{name}.s");
                let success = self.store.ap(&s_name);
                fresh.push(s_name);
                Recall::Outcome { success }
            }
            Answer::Any => {
                let (s_name, f_name) = (format!("{name}.s"), format!("{name}.f"));
                let success = self.store.ap(&s_name);
                let failure = self.store.ap(&f_name);
                fresh.extend([s_name, f_name]);
                Recall::Any { success, failure }
            }
        }
    }
}
