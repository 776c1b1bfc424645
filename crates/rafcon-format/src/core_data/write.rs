//! Writing a state's `core_data.json` as RAFCON writes it: keys in RAFCON's order, its class names.

use super::read::{Q_DATA_FLOW, Q_INCOME, Q_INPUT, Q_OUTCOME, Q_OUTPUT, Q_SCOPED, Q_TRANSITION, QUALNAME};
use rafcon_model::{DataFlow, DataPort, Json, Outcome, State, StateId, StateKind, Transition, Value, value::JsonSink};
/// The `core_data.json` of a state as it is written: JSON with the state's values in place, borrowed, so
/// that a huge default value is written straight from the model.
pub(crate) enum Out<'a> {
    Json(Json),
    Value(&'a Value),
    /// An object; its entries in the order written.
    Object(Vec<(String, Out<'a>)>),
}

impl Out<'_> {
    /// An object with the entries sorted by key, as `sort_keys=True` writes plain string keys.
    fn sorted(mut entries: Vec<(String, Out<'_>)>) -> Out<'_> {
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        Out::Object(entries)
    }

    pub fn emit(&self, sink: &mut dyn JsonSink) {
        match self {
            Out::Json(j) => rafcon_model::value::emit_json(j, sink),
            Out::Value(v) => v.encode_into(sink),
            Out::Object(entries) => {
                sink.begin_object(entries.len());
                for (k, v) in entries {
                    sink.key(k);
                    v.emit(sink);
                }
                sink.end_object();
            }
        }
    }
}

fn q(name: &str) -> (String, Out<'static>) {
    (QUALNAME.to_string(), Out::Json(Json::Str(name.to_string())))
}

fn id_map<'m, K: Copy + Into<i64> + 'm, V: 'm>(
    m: impl IntoIterator<Item = (&'m K, &'m V)>,
    f: impl Fn(&'m V) -> Out<'m>,
) -> Out<'m> {
    // Both maps keep the integer ids in order, which is RAFCON's numeric key order.
    Out::Object(m.into_iter().map(|(k, v)| ((*k).into().to_string(), f(v))).collect())
}

fn json<'a>(j: Json) -> Out<'a> {
    Out::Json(j)
}

fn opt_state<'a>(s: &Option<StateId>) -> Out<'a> {
    json(s.as_ref().map_or(Json::Null, |s| Json::Str(s.as_str().to_string())))
}

fn opt_num<'a>(n: Option<i64>) -> Out<'a> {
    json(n.map_or(Json::Null, Json::Int))
}

fn port_json<'a>(p: &'a DataPort, class: &str) -> Out<'a> {
    Out::sorted(vec![
        q(class),
        ("data_port_id".into(), json(Json::Int(p.id.0))),
        ("data_type".into(), json(Json::Object(vec![("__type__".into(), Json::Str(p.data_type.to_type_string()))]))),
        ("default_value".into(), Out::Value(&p.default_value)),
        ("name".into(), json(Json::Str(p.name.clone()))),
    ])
}

/// The `core_data.json` RAFCON writes for `s` (children are not part of it).
pub(crate) fn encode_state(s: &State) -> Out<'_> {
    let outcomes = id_map(&s.outcomes, |o: &Outcome| {
        Out::sorted(vec![
            q(Q_OUTCOME),
            ("name".into(), json(Json::Str(o.name.clone()))),
            ("outcome_id".into(), json(Json::Int(o.id.0))),
        ])
    });
    let mut e = vec![
        q(s.state_type().qualname()),
        ("name".into(), json(Json::Str(s.name.clone()))),
        ("outcomes".into(), outcomes),
        ("state_id".into(), json(Json::Str(s.id.as_str().to_string()))),
    ];
    if let StateKind::Library(l) = &s.kind {
        let values = |m| id_map(m, Out::Value);
        let flags = |m| id_map(m, |b: &bool| json(Json::Bool(*b)));
        e.extend([
            ("library_path".into(), json(Json::Str(l.library_path.clone()))),
            ("library_name".into(), json(Json::Str(l.library_name.clone()))),
            ("version".into(), json(l.version.as_ref().map_or(Json::Null, |v| Json::Str(v.clone())))),
            ("input_data_port_runtime_values".into(), values(&l.input_data_port_runtime_values)),
            ("use_runtime_value_input_data_ports".into(), flags(&l.use_runtime_value_input_data_ports)),
            ("output_data_port_runtime_values".into(), values(&l.output_data_port_runtime_values)),
            ("use_runtime_value_output_data_ports".into(), flags(&l.use_runtime_value_output_data_ports)),
        ]);
        return Out::sorted(e);
    }
    e.extend([
        ("description".into(), json(s.description.as_ref().map_or(Json::Null, |d| Json::Str(d.clone())))),
        ("income".into(), Out::Object(vec![q(Q_INCOME)])),
        ("input_data_ports".into(), id_map(&s.input_data_ports, |p| port_json(p, Q_INPUT))),
        ("output_data_ports".into(), id_map(&s.output_data_ports, |p| port_json(p, Q_OUTPUT))),
    ]);
    if let Some(c) = s.container() {
        e.extend([
            ("scoped_variables".into(), id_map(&c.scoped_variables, |p| port_json(p, Q_SCOPED))),
            (
                "transitions".into(),
                id_map(&c.transitions, |t: &Transition| {
                    Out::sorted(vec![
                        q(Q_TRANSITION),
                        ("from_outcome".into(), opt_num(t.from_outcome.map(|o| o.0))),
                        ("from_state".into(), opt_state(&t.from_state)),
                        ("to_outcome".into(), opt_num(t.to_outcome.map(|o| o.0))),
                        ("to_state".into(), opt_state(&t.to_state)),
                        ("transition_id".into(), json(Json::Int(t.id.0))),
                    ])
                }),
            ),
            (
                "data_flows".into(),
                id_map(&c.data_flows, |f: &DataFlow| {
                    Out::sorted(vec![
                        q(Q_DATA_FLOW),
                        ("data_flow_id".into(), json(Json::Int(f.id.0))),
                        ("from_key".into(), json(Json::Int(f.from_key.0))),
                        ("from_state".into(), json(Json::Str(f.from_state.as_str().to_string()))),
                        ("to_key".into(), json(Json::Int(f.to_key.0))),
                        ("to_state".into(), json(Json::Str(f.to_state.as_str().to_string()))),
                    ])
                }),
            ),
        ]);
    }
    Out::sorted(e)
}
