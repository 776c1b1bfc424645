//! The data a state activation receives and produces: values by data port id, plus RAFCON's `error` key.

use rafcon_model::IdMap;
use rafcon_model::{DataPort, DataPortId, State, Value};

/// Input or output values of one activation, by port id, in port order. `error` is RAFCON's reserved key
/// (spec 5.9): the exception of an aborted state, or handed to the next sibling as input.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PortValues {
    pub ports: Vec<(DataPortId, Value)>,
    pub error: Option<Value>,
    /// Keys a root execution state's script wrote that are no output port, in writing order (RAFCON
    /// reports the root's whole output dict).
    pub extra: Vec<(String, Value)>,
}

impl PortValues {
    pub fn new() -> PortValues {
        PortValues::default()
    }

    /// Every port with the given value function, in port order.
    pub fn from_ports(ports: &IdMap<DataPortId, DataPort>, mut value: impl FnMut(&DataPort) -> Value) -> PortValues {
        PortValues { ports: ports.values().map(|p| (p.id, value(p))).collect(), error: None, extra: Vec::new() }
    }

    pub fn get(&self, id: DataPortId) -> Option<&Value> {
        self.ports.iter().find(|(i, _)| *i == id).map(|(_, v)| v)
    }

    /// Sets a port's value; a port not present yet is added.
    pub fn set(&mut self, id: DataPortId, value: Value) {
        match self.ports.iter_mut().find(|(i, _)| *i == id) {
            Some(slot) => slot.1 = value,
            None => self.ports.push((id, value)),
        }
    }

    pub fn len(&self) -> usize {
        self.ports.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ports.is_empty() && self.error.is_none() && self.extra.is_empty()
    }

    /// `(name, value)` pairs, names taken from the given ports (inputs or outputs of `state`).
    pub fn named<'a>(
        &'a self,
        ports: &'a IdMap<DataPortId, DataPort>,
    ) -> impl Iterator<Item = (&'a str, &'a Value)> + 'a {
        self.ports.iter().filter_map(move |(id, v)| ports.get(id).map(|p| (p.name.as_str(), v)))
    }

    /// The value of the port named `name` among `ports`.
    pub fn get_named(&self, ports: &IdMap<DataPortId, DataPort>, name: &str) -> Option<&Value> {
        let id = ports.values().find(|p| p.name == name)?.id;
        self.get(id)
    }

    /// Named inputs of `state` (plus `error` if present), e.g. for display.
    pub fn named_inputs(&self, state: &State) -> Vec<(String, Value)> {
        self.with_error(self.named(&state.input_data_ports))
    }

    /// Named outputs of `state` (plus `error` if present).
    pub fn named_outputs(&self, state: &State) -> Vec<(String, Value)> {
        self.with_error(self.named(&state.output_data_ports))
    }

    fn with_error<'a>(&'a self, it: impl Iterator<Item = (&'a str, &'a Value)>) -> Vec<(String, Value)> {
        let mut v: Vec<(String, Value)> = it.map(|(n, v)| (n.to_string(), v.clone())).collect();
        v.extend(self.extra.iter().cloned());
        if let Some(e) = &self.error {
            v.push(("error".into(), e.clone()));
        }
        v
    }
}
