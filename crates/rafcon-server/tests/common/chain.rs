//! A chain of execution states that each add one (the `chain` workload of ../shared/bench, built in
//! memory), and a script host that runs it without Python: for the load test and the events benchmark.

#![allow(dead_code)]

use rafcon_engine::{ScriptCall, ScriptHost, ScriptOutcome};
use rafcon_model::*;
use std::sync::Arc;

/// Every execution state adds one: `y = x + 1` (after sleeping for the given time).
pub struct AddOne(pub std::time::Duration);

impl ScriptHost for AddOne {
    fn name(&self) -> &str {
        "add-one"
    }

    fn execute(&self, call: &mut ScriptCall<'_>) -> ScriptOutcome {
        if !self.0.is_zero() {
            std::thread::sleep(self.0);
        }
        let x = call.input("x").and_then(Value::as_i64).unwrap_or(0);
        call.set_output("y", Value::Int(x + 1));
        ScriptOutcome::Returned(Value::Int(0))
    }
}

fn port(id: i64, name: &str) -> DataPort {
    DataPort { id: DataPortId(id), name: name.into(), data_type: DataType::new("int"), default_value: Value::Int(0) }
}

/// A root hierarchy with `n` execution states in sequence; `x` flows through them.
pub fn chain(n: usize) -> StateMachine {
    let mut root = State::new(StateType::Hierarchy, "chain");
    root.id = StateId::new("CHAINR");
    root.input_data_ports.insert(DataPortId(0), port(0, "x"));
    root.output_data_ports.insert(DataPortId(1), port(1, "y"));
    let mut c = Container::default();
    let ids: Vec<StateId> = (0..n).map(|i| StateId::new(format!("S{i:05}"))).collect();
    for (i, id) in ids.iter().enumerate() {
        let mut s = State::new(StateType::Execution, format!("step {i}"));
        s.id = id.clone();
        s.input_data_ports.insert(DataPortId(0), port(0, "x"));
        s.output_data_ports.insert(DataPortId(1), port(1, "y"));
        c.states.insert(id.clone(), Arc::new(s));
        let t = TransitionId(i as i64 + 1);
        let (to_state, to_outcome) =
            if i + 1 < n { (Some(ids[i + 1].clone()), None) } else { (Some(root.id.clone()), Some(OutcomeId(0))) };
        c.transitions.insert(
            t,
            Transition { id: t, from_state: Some(id.clone()), from_outcome: Some(OutcomeId(0)), to_state, to_outcome },
        );
        let f = DataFlowId(i as i64 + 1);
        let (from_state, from_key) =
            if i == 0 { (root.id.clone(), DataPortId(0)) } else { (ids[i - 1].clone(), DataPortId(1)) };
        c.data_flows.insert(f, DataFlow { id: f, from_state, from_key, to_state: id.clone(), to_key: DataPortId(0) });
    }
    let start = TransitionId(0);
    c.transitions.insert(
        start,
        Transition {
            id: start,
            from_state: None,
            from_outcome: None,
            to_state: Some(ids[0].clone()),
            to_outcome: None,
        },
    );
    let last = DataFlowId(n as i64 + 1);
    c.data_flows.insert(
        last,
        DataFlow {
            id: last,
            from_state: ids[n - 1].clone(),
            from_key: DataPortId(1),
            to_state: root.id.clone(),
            to_key: DataPortId(1),
        },
    );
    root.kind = StateKind::Hierarchy(c);
    let mut sm = StateMachine::new(root);
    sm.creation_time = "2024-01-01 00:00:00".into();
    sm
}

/// The engine side with [`AddOne`]; make it on a normal-priority thread (as `rafcon serve` makes it on its
/// main thread), since engines inherit the priority of the thread that starts them.
pub fn execution(delay: std::time::Duration) -> rafcon_server::engine_exec::EngineExecution {
    let gvm = Arc::new(rafcon_engine::GlobalVariableManager::new());
    rafcon_server::engine_exec::EngineExecution::new(
        Arc::new(AddOne(delay)),
        gvm,
        rafcon_engine::EngineConfig::default(),
    )
}

/// A server with a chain of `n` states saved in `dir`, open as machine `m1`, with an editor `token`.
pub async fn serve_chain(
    dir: &std::path::Path,
    n: usize,
    token: &str,
    execution: rafcon_server::engine_exec::EngineExecution,
) -> rafcon_server::Running {
    let m = dir.join("chain");
    rafcon_format::save(&chain(n), &m).expect("save the chain");
    let mut tokens = rafcon_server::Tokens::new();
    tokens.add(token, rafcon_server::Role::Editor);
    let opts = rafcon_server::ServeOptions {
        bind: "127.0.0.1:0".parse().expect("address"),
        tokens,
        machines: vec![m],
        workspaces: vec![],
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(execution),
    };
    rafcon_server::start(opts).await.expect("server").0
}
