//! The task registry: every task crate submits a [`TaskRegistration`] through `inventory`.
//!
//! Registration happens before `main` (inventory's life-before-main constructors), so a task
//! crate only has to be linked into the binary. Rust does not link a dependency that no code
//! names, so a binary must name each task crate it wants (`use my_task as _;`) — the `physhsi`
//! binary does that for the built-in tasks and [`crate::cli::run`] is the entry point a
//! third-party binary calls after naming its own crates.

use super::Task;

/// One registered task: its name, a one-line description and a factory.
pub struct TaskRegistration {
    /// Name used on the command line (`physhsi run <name>`), snake_case.
    pub name: &'static str,
    /// One line describing what the task trains.
    pub description: &'static str,
    /// Builds the task.
    pub make: fn() -> Box<dyn Task>,
}

inventory::collect!(TaskRegistration);

/// Registers a task with the framework: `register_task!("name", "one line", || Box::new(MyTask))`.
/// Use it once at the top level of a task crate.
#[macro_export]
macro_rules! register_task {
    ($name:expr, $description:expr, $make:expr) => {
        $crate::inventory::submit! {
            $crate::task::TaskRegistration { name: $name, description: $description, make: $make }
        }
    };
}

/// A task name that no linked crate registered.
#[derive(Debug, Clone, thiserror::Error)]
#[error("unknown task `{name}`; registered tasks: {}", if known.is_empty() { "(none)".to_string() } else { known.join(", ") })]
pub struct UnknownTask {
    /// The name that was asked for.
    pub name: String,
    /// The registered names, sorted.
    pub known: Vec<&'static str>,
}

/// All registered tasks, sorted by name.
pub fn registered_tasks() -> Vec<&'static TaskRegistration> {
    let mut tasks: Vec<&'static TaskRegistration> = inventory::iter::<TaskRegistration>.into_iter().collect();
    tasks.sort_by_key(|t| t.name);
    tasks
}

/// The registration named `name`, or an error listing the registered ones.
pub fn find_task(name: &str) -> Result<&'static TaskRegistration, UnknownTask> {
    let tasks = registered_tasks();
    tasks
        .iter()
        .copied()
        .find(|t| t.name == name)
        .ok_or_else(|| UnknownTask { name: name.to_string(), known: tasks.iter().map(|t| t.name).collect() })
}

/// Names registered more than once (each is a packaging mistake: two crates claim one name).
pub fn duplicate_names() -> Vec<&'static str> {
    let tasks = registered_tasks();
    let mut dups: Vec<&'static str> =
        tasks.windows(2).filter(|w| w[0].name == w[1].name).map(|w| w[0].name).collect();
    dups.dedup();
    dups
}
