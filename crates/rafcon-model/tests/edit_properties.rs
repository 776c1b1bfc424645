//! Property test: arbitrary sequences of edits never panic, never leave a rule violated, leave the machine
//! untouched when refused, and undoing every applied edit restores the original exactly.

#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use proptest::sample::Index;
use rafcon_model::*;
use std::path::Path;
use std::sync::Arc;

fn fixture(name: &str) -> StateMachine {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rafcon_saved").join(name);
    rafcon_format::load(&dir).machine.unwrap()
}

/// One random edit, described by numbers that are interpreted against the machine as it is then.
#[derive(Debug, Clone)]
struct Recipe {
    op: u8,
    a: Index,
    b: Index,
    c: Index,
    d: Index,
    name: String,
    value: i64,
}

fn recipe() -> impl Strategy<Value = Recipe> {
    (
        any::<u8>(),
        any::<Index>(),
        any::<Index>(),
        any::<Index>(),
        any::<Index>(),
        prop::sample::select(vec!["a", "b", "success", "x y", "", "a/b", "aborted"]),
        -2i64..4,
    )
        .prop_map(|(op, a, b, c, d, name, value)| Recipe { op, a, b, c, d, name: name.to_string(), value })
}

fn pick<T: Clone>(v: &[T], i: &Index) -> Option<T> {
    if v.is_empty() { None } else { Some(v[i.index(v.len())].clone()) }
}

const TYPES: [&str; 5] = ["int", "float", "str", "object", "bool"];
const KINDS: [PortKind; 3] = [PortKind::Input, PortKind::Output, PortKind::Scoped];
const STATE_TYPES: [StateType; 4] =
    [StateType::Execution, StateType::Hierarchy, StateType::PreemptiveConcurrency, StateType::BarrierConcurrency];

/// Port ends (state id, port id) usable inside container `c` (whose own id is `own`).
fn ends(sm: &StateMachine, c: &StatePath) -> Vec<(StateId, DataPortId)> {
    let Ok(s) = sm.state(c) else { return vec![] };
    let mut out: Vec<(StateId, DataPortId)> = Vec::new();
    for k in KINDS {
        out.extend(s.ports(k).into_iter().flat_map(|m| m.keys()).map(|id| (s.id.clone(), *id)));
    }
    for ch in s.children() {
        out.extend(ch.input_data_ports.keys().chain(ch.output_data_ports.keys()).map(|id| (ch.id.clone(), *id)));
    }
    out
}

fn build(sm: &StateMachine, r: &Recipe) -> Option<Edit> {
    let mut paths = Vec::new();
    sm.walk(false, &mut |p, _| paths.push(p.clone()));
    let containers: Vec<StatePath> =
        paths.iter().filter(|p| sm.state(p).is_ok_and(|s| s.container().is_some())).cloned().collect();
    let path = pick(&paths, &r.a)?;
    let state = sm.state(&path).ok()?.clone();
    let container = pick(&containers, &r.a);
    let children = |c: &StatePath| -> Vec<StateId> {
        sm.state(c).map(|s| s.children().map(|x| x.id.clone()).collect()).unwrap_or_default()
    };
    let ty = DataType::new(TYPES[r.c.index(TYPES.len())]);
    Some(match r.op % 20 {
        0 => {
            let mut s = State::new(STATE_TYPES[r.b.index(4)], if r.name.is_empty() { "new" } else { &r.name });
            if r.value == 0 {
                s.id = pick(&paths, &r.d)?.last()?.clone(); // provoke id clashes
            }
            Edit::AddState { parent: container?, state: Box::new(s), index: Some(r.c.index(5)) }
        }
        1 => Edit::RemoveState { path },
        2 => Edit::SetName { path, name: r.name.clone() },
        3 => Edit::AddOutcome {
            path,
            id: if r.value > 0 { Some(OutcomeId(r.value)) } else { None },
            name: r.name.clone(),
        },
        4 => Edit::RemoveOutcome { path, id: pick(&state.outcomes.keys().copied().collect::<Vec<_>>(), &r.b)? },
        5 => Edit::AddPort {
            path,
            kind: KINDS[r.b.index(3)],
            id: None,
            name: r.name.clone(),
            data_type: ty,
            default_value: Value::Int(r.value),
        },
        6 => {
            let (kind, id) = pick(
                &KINDS
                    .iter()
                    .flat_map(|k| state.ports(*k).into_iter().flat_map(move |m| m.keys().map(move |i| (*k, *i))))
                    .collect::<Vec<_>>(),
                &r.b,
            )?;
            Edit::RemovePort { path, kind, id }
        }
        7 | 8 => {
            let c = container?;
            let own = sm.state(&c).ok()?.clone();
            let kids = children(&c);
            let from = pick(&kids, &r.b);
            let from_outcome = from
                .as_ref()
                .and_then(|f| own.child(f))
                .and_then(|s| pick(&s.outcomes.keys().copied().collect::<Vec<_>>(), &r.c));
            let (to_state, to_outcome) = if r.value % 2 == 0 {
                (own.id.clone(), pick(&own.outcomes.keys().copied().collect::<Vec<_>>(), &r.d))
            } else {
                (pick(&kids, &r.d)?, None)
            };
            let (from_state, from_outcome) = if r.value < 0 { (None, None) } else { (from, from_outcome) };
            if r.op % 20 == 8 {
                let id = pick(&own.container()?.transitions.keys().copied().collect::<Vec<_>>(), &r.a)?;
                Edit::ModifyTransition { container: c, id, from_state, from_outcome, to_state, to_outcome }
            } else {
                Edit::AddTransition { container: c, id: None, from_state, from_outcome, to_state, to_outcome }
            }
        }
        9 => {
            let c = container?;
            let id = pick(&sm.state(&c).ok()?.container()?.transitions.keys().copied().collect::<Vec<_>>(), &r.b)?;
            Edit::RemoveTransition { container: c, id }
        }
        10 | 11 => {
            let c = container?;
            let e = ends(sm, &c);
            let (fs, fk) = pick(&e, &r.b)?;
            let (ts, tk) = pick(&e, &r.c)?;
            if r.op % 20 == 11 {
                let id = pick(&sm.state(&c).ok()?.container()?.data_flows.keys().copied().collect::<Vec<_>>(), &r.d)?;
                Edit::ModifyDataFlow { container: c, id, from_state: fs, from_key: fk, to_state: ts, to_key: tk }
            } else {
                Edit::AddDataFlow { container: c, id: None, from_state: fs, from_key: fk, to_state: ts, to_key: tk }
            }
        }
        12 => {
            let c = container?;
            let id = pick(&sm.state(&c).ok()?.container()?.data_flows.keys().copied().collect::<Vec<_>>(), &r.b)?;
            Edit::RemoveDataFlow { container: c, id }
        }
        13 => Edit::ChangeStateType { path, state_type: STATE_TYPES[r.b.index(4)] },
        14 => {
            let c = container?;
            let kids = children(&c);
            let n = 1 + r.c.index(kids.len().max(1));
            let start = r.b.index(kids.len().max(1));
            let states: Vec<StateId> = kids.iter().cycle().skip(start).take(n.min(kids.len())).cloned().collect();
            let svs: Vec<DataPortId> =
                sm.state(&c).ok()?.scoped_variables()?.keys().take(r.d.index(2)).copied().collect();
            Edit::Group {
                container: c,
                states,
                scoped_variables: svs,
                new_state_id: None,
                name: Some(r.name.clone()),
                counters: None,
                counters_after: None,
            }
        }
        15 => Edit::Ungroup { path, counters: None, counters_after: None },
        16 | 17 => {
            let (kind, id) = pick(
                &KINDS
                    .iter()
                    .flat_map(|k| state.ports(*k).into_iter().flat_map(move |m| m.keys().map(move |i| (*k, *i))))
                    .collect::<Vec<_>>(),
                &r.b,
            )?;
            if r.op % 20 == 16 {
                Edit::SetPortDefault {
                    path,
                    kind,
                    id,
                    default_value: if r.value == 3 { Value::str("7") } else { Value::Int(r.value) },
                }
            } else {
                Edit::SetPortType { path, kind, id, data_type: ty, default_value: None, keep_default: false }
            }
        }
        18 => Edit::RenameOutcome {
            path,
            id: pick(&state.outcomes.keys().copied().collect::<Vec<_>>(), &r.b)?,
            name: r.name.clone(),
        },
        _ => Edit::SetMeta { path, meta: Value::Tuple(vec![Value::Int(r.value), Value::str(r.name.clone())]) },
    })
}

fn violations(sm: &StateMachine) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    rules::check_tree(&sm.root, &sm.root_path(), &mut out);
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_edit_sequences_keep_the_machine_valid_and_undo_exactly(
        base in prop::sample::select(vec!["counting_loop", "all_types"]),
        recipes in prop::collection::vec(recipe(), 1..40),
    ) {
        let original = fixture(base);
        prop_assert!(violations(&original).is_empty());
        let mut sm = original.clone();
        let mut inverses = Vec::new();
        for r in &recipes {
            let Some(edit) = build(&sm, r) else { continue };
            let before = sm.clone();
            match apply(&mut sm, edit.clone()) {
                Ok(a) => {
                    let v = violations(&sm);
                    prop_assert!(v.is_empty(), "{edit:?} left {v:#?}");
                    inverses.push(a.inverse);
                }
                Err(_) => prop_assert_eq!(&sm, &before, "a refused edit changed the machine: {:?}", edit),
            }
        }
        for inv in inverses.into_iter().rev() {
            apply(&mut sm, inv).unwrap();
        }
        prop_assert!(Arc::ptr_eq(&sm.root, &original.root) || sm == original);
        prop_assert_eq!(sm, original);
    }
}
