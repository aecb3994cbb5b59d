//! The scalable LTL families of [`crate::ltl::families`] as the behavior
//! trees they describe, for benchmarks of the engines on composed formulas:
//! the tree's spec holds exactly when the flat formula is unsatisfiable
//! (both are unsatisfiable for every `n`, so every spec holds).

/// A project's files: (path relative to the project root, contents).
pub type Files = Vec<(&'static str, String)>;

/// `patrol(n)` as a tree: a ReactiveFallback of `n` alarm handlers
/// (`ReactiveSequence(IsAlarm_i, Respond_i)`, the response running until the
/// alarm is lowered) and then `Patrol`, in an environment where every alarm
/// eventually stays raised or stays lowered; spec `G F patrolling`.
pub fn patrol_tree(n: usize) -> Files {
    let handlers: String = (0..n)
        .map(|i| format!("<ReactiveSequence><IsAlarm{i}/><Respond{i}/></ReactiveSequence>"))
        .collect();
    let xml = tree(&format!(
        "<ReactiveFallback>{handlers}<Patrol/></ReactiveFallback>"
    ));
    let mut toml = String::from(PROJECT);
    for i in 0..n {
        toml += &condition(&format!("IsAlarm{i}"), &format!("a{i}"));
        toml += &action(&format!("Respond{i}"), &format!("F !a{i}"));
    }
    toml += &action("Patrol", "patrolling");
    let settle: Vec<String> = (0..n).map(|i| format!("(F G a{i} | F G !a{i})")).collect();
    toml += &format!(
        "[environments.settle]\nguarantee = \"{}\"\n\n[[specs]]\nname = \"patrols\"\n\
         tree = \"Main\"\nenvironment = \"settle\"\nformula = \"G F patrolling\"\n",
        settle.join(" & ")
    );
    vec![("tree.xml", xml), ("btltl.toml", toml)]
}

/// [`patrol_tree`] with `extra` more specs on it, each a different
/// weakening of `G F patrolling` (so that no two are the same question):
/// a repository of many obligations of one shape, for measuring `--jobs`.
pub fn patrol_tree_with_specs(n: usize, extra: usize) -> Files {
    let mut files = patrol_tree(n);
    let (_, manifest) = files
        .iter_mut()
        .find(|(path, _)| *path == "btltl.toml")
        .expect("a manifest");
    let n = n.max(1);
    for k in 0..extra {
        let (i, j) = (k % n, (k / n) % n);
        manifest.push_str(&format!(
            "\n[[specs]]\nname = \"patrols-or-{k}\"\ntree = \"Main\"\nenvironment = \"settle\"\n\
             formula = \"G F (patrolling | a{i} & F a{j})\"\n"
        ));
    }
    files
}

/// `sticky(n)` as a tree: a ReactiveFallback of `n` tasks
/// (`ReactiveSequence(Inverter(IsDone_i), Task_i)`, the task running until its
/// flag is set), in an environment where a set flag stays set; spec: every
/// flag is eventually set.
pub fn sticky_tree(n: usize) -> Files {
    let tasks: String = (0..n)
        .map(|i| {
            format!(
                "<ReactiveSequence><Inverter><IsDone{i}/></Inverter><Task{i}/></ReactiveSequence>"
            )
        })
        .collect();
    let xml = tree(&format!("<ReactiveFallback>{tasks}</ReactiveFallback>"));
    let mut toml = String::from(PROJECT);
    for i in 0..n {
        toml += &condition(&format!("IsDone{i}"), &format!("d{i}"));
        toml += &action(&format!("Task{i}"), &format!("F d{i}"));
    }
    let keep: Vec<String> = (0..n).map(|i| format!("(d{i} -> X d{i})")).collect();
    let all: Vec<String> = (0..n).map(|i| format!("d{i}")).collect();
    toml += &format!(
        "[environments.sticky]\nguarantee = \"G({})\"\n\n[[specs]]\nname = \"all-done\"\n\
         tree = \"Main\"\nenvironment = \"sticky\"\nformula = \"F({})\"\n",
        keep.join(" & "),
        all.join(" & ")
    );
    vec![("tree.xml", xml), ("btltl.toml", toml)]
}

/// The manifest's first lines: one tree file.
const PROJECT: &str = "[project]\ntrees = [\"tree.xml\"]\n\n";

/// The contract of a condition leaf that succeeds exactly when `p` holds.
fn condition(leaf: &str, p: &str) -> String {
    format!("[contracts.{leaf}]\nsuccess = \"{p}\"\nfailure = \"!{p}\"\n\n")
}

/// The contract of an action leaf that never completes and guarantees
/// `guarantee` while it runs.
fn action(leaf: &str, guarantee: &str) -> String {
    format!(
        "[contracts.{leaf}]\nsuccess = \"false\"\nfailure = \"false\"\nguarantee = \"{guarantee}\"\n\n"
    )
}

fn tree(body: &str) -> String {
    format!(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\
         <BehaviorTree ID=\"Main\">{body}</BehaviorTree></root>\n"
    )
}

/// Write `files` into the folder `dir` (created).
pub fn write(dir: &std::path::Path, files: &Files) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (path, text) in files {
        std::fs::write(dir.join(path), text)?;
    }
    Ok(())
}
