"""`rafcon.core.states.container_state`: `ContainerState`, the base of the states with children. Every change
is an edit of the container's machine, checked by the model's rules: an invalid transition or data flow
raises `ValueError` (`rafcon_rs.RuleViolation`, whose `rule` names the rule) and changes nothing; unknown ids
raise `AttributeError`, as in RAFCON."""

from rafcon.core.id_generator import generate_data_flow_id, generate_data_port_id, generate_transition_id, \
    state_id_generator
from rafcon.core.states.state import State, _Elements, _port_type
from rafcon.utils import log

logger = log.get_logger(__name__)


class ContainerState(State):
    __slots__ = ()

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, states=None, transitions=None, data_flows=None, start_state_id=None,
                 scoped_variables=None, missing_library_meta_data=None, is_dummy=False, safe_init=True):
        kind = type(self)._kind
        if kind is None:
            raise TypeError("%s cannot be instantiated: make one of its subclasses" % type(self).__name__)
        from rafcon.core.script import DEFAULT_SCRIPT
        self._make(kind, name, state_id, DEFAULT_SCRIPT)
        self._take_elements(input_data_ports, output_data_ports, outcomes)
        self._take_children(states, transitions, data_flows, start_state_id, scoped_variables)

    def _take_children(self, states, transitions, data_flows, start_state_id, scoped_variables):
        for sv_id, sv in (scoped_variables or {}).items():
            self._add_port("scoped", sv.name, _port_type(sv.data_type), sv.default_value, sv_id)
        for child in (states or {}).values():
            self.add_state(child)
        for t_id, t in (transitions or {}).items():
            self.add_transition(t.from_state, t.from_outcome, t.to_state, t.to_outcome, t_id)
        for f_id, f in (data_flows or {}).items():
            self.add_data_flow(f.from_state, f.from_key, f.to_state, f.to_key, f_id)
        if start_state_id is not None:
            self.start_state_id = start_state_id

    def __str__(self):
        return "{2} with name '{0}' and id '{1}'".format(self.name, self.state_id, type(self).__name__)

    def __contains__(self, item):
        from rafcon.core.state_elements.state_element import StateElement
        if not isinstance(item, (State, StateElement)):
            return False
        return State.__contains__(self, item) or item in self.states.values() \
            or item in self.transitions.values() or item in self.data_flows.values() \
            or item in self.scoped_variables.values()

    # ------------------------------------------------------------------------------------------ reading

    @property
    def states(self):
        """The children by id, as they are now (edits included)."""
        return _Elements(self._states(), self._states)

    @states.setter
    def states(self, states):
        if not isinstance(states, dict):
            raise TypeError("states must be of type dict")
        for state_id in list(self.states):
            self.remove_state(state_id, force=True)
        for child in states.values():
            self.add_state(child)

    @property
    def transitions(self):
        return _Elements(self._transitions(), self._transitions)

    @transitions.setter
    def transitions(self, transitions):
        from rafcon.core.state_elements.transition import Transition
        self._replace_connections("transition", transitions, Transition, self.transitions,
                                  lambda t: (t.from_state, t.from_outcome, t.to_state, t.to_outcome),
                                  self._add_transition, self._remove_transition)

    @property
    def data_flows(self):
        return _Elements(self._data_flows(), self._data_flows)

    @data_flows.setter
    def data_flows(self, data_flows):
        from rafcon.core.state_elements.data_flow import DataFlow
        self._replace_connections("data_flow", data_flows, DataFlow, self.data_flows,
                                  lambda d: (d.from_state, d.from_key, d.to_state, d.to_key),
                                  self._add_data_flow, self._remove_data_flow)

    def _replace_connections(self, kind, new, cls, old, ends, add, remove):
        """RAFCON's `transitions`/`data_flows` setters: the dict's checks (`TypeError`, `AttributeError`),
        then all of them in place of the old ones; one that does not fit restores the old ones and raises."""
        if not isinstance(new, dict):
            raise TypeError("%ss must be of type dict" % kind)
        if [k for k, c in new.items() if not isinstance(c, cls)]:
            raise TypeError("element of %ss must be of type %s" % (kind, cls.__name__))
        if [k for k, c in new.items() if k != c.state_element_id]:
            raise AttributeError("The key of the %s dictionary and the id of the %s do not match" % (kind, kind))
        wanted = [(k, ends(c)) for k, c in new.items()]
        before = [(k, ends(c)) for k, c in old.items()]
        for k in list(old):
            remove(k)
        try:
            for k, e in wanted:
                add(*e, k)
        except Exception:
            for k in list(self.transitions if kind == "transition" else self.data_flows):
                remove(k)
            for k, e in before:
                add(*e, k)
            raise

    @property
    def scoped_variables(self):
        return _Elements(self._scoped_variables(), self._scoped_variables)

    @property
    def scoped_data(self):
        """The container's scoped data as it is now: `str(port id) + state id` → `ScopedData` (read from the
        in-memory execution history of a running machine; empty otherwise)."""
        return self._scoped_data()

    @property
    def start_state_id(self):
        return self._start_state_id()

    @start_state_id.setter
    def start_state_id(self, start_state_id):
        self._set_start(start_state_id, None)

    def _set_start(self, start_state_id, to_outcome):
        if start_state_id is not None and start_state_id not in self.states:
            raise ValueError("start_state_id does not exist")
        for tid, t in self.transitions.items():
            if t.from_state is None:
                # the same start state: nothing to do
                if t.to_state == start_state_id:
                    return
                self._remove_transition(tid)
                break
        if start_state_id is not None:
            self.add_transition(None, None, start_state_id, to_outcome)

    def get_start_state(self, set_final_outcome=False):
        sid = self.start_state_id
        if sid is None:
            return None
        if sid == self.state_id:
            return self
        return self._state(sid)

    def set_start_state(self, state):
        """Makes `state` (a child or its id; None: none) the start state."""
        if state is None:
            self.start_state_id = None
        elif isinstance(state, State):
            self.start_state_id = state.state_id
        else:
            self.start_state_id = state

    def get_states_statistics(self, hierarchy_level):
        number = 1
        depth = hierarchy_level + 1
        for child in self.states.values():
            n, d = child.get_states_statistics(hierarchy_level + 1)
            number += n
            depth = max(depth, d)
        return number, depth

    def get_number_of_transitions(self):
        return len(self.transitions) + sum(c.get_number_of_transitions() for c in self.states.values())

    def get_number_of_data_flows(self):
        return len(self.data_flows) + sum(c.get_number_of_data_flows() for c in self.states.values())

    def get_outcome(self, state_id, outcome_id):
        if state_id == self.state_id:
            return self.outcomes.get(outcome_id)
        child = self._state(state_id)
        if child is not None:
            return child.outcomes.get(outcome_id)
        return None

    def get_data_port(self, state_id, port_id):
        if state_id == self.state_id:
            return self.get_data_port_by_id(port_id)
        child = self._state(state_id)
        return None if child is None else child.get_data_port_by_id(port_id)

    def get_data_port_by_id(self, data_port_id):
        port = State.get_data_port_by_id(self, data_port_id)
        if port is not None:
            return port
        return self.scoped_variables.get(data_port_id)

    def get_data_port_ids(self):
        return list(self.scoped_variables) + list(self.input_data_ports) + list(self.output_data_ports)

    # ------------------------------------------------------------------------------------------ states

    def add_state(self, state, storage_load=False):
        """Adds a state made with the state classes and returns its id (a new one if its id is taken here);
        the object stands for the child from now on."""
        if not isinstance(state, State):
            raise AssertionError("add_state needs a state, got %r" % (state,))
        own, state_id = self.state_id, state.state_id
        while state_id == own or self._state(state_id) is not None:
            state.change_state_id()
            state_id = state.state_id
        return self._add_state(state)

    def remove_state(self, state_id, recursive=True, force=False, destroy=True):
        """Removes a child with its transitions and data flows; `AttributeError` if there is none. Returns the
        removed state (a state of no machine from then on)."""
        if not isinstance(state_id, str) or self._state(state_id) is None:
            raise AttributeError("State_id %s does not exist" % state_id)
        if recursive and not destroy:
            raise AttributeError("The recursive flag requires the destroy flag to be set, too.")
        removed = self._remove_state(state_id)
        return removed

    def remove(self, state_element, recursive=True, force=False, destroy=True):
        from rafcon.core.state_elements.data_flow import DataFlow
        from rafcon.core.state_elements.scope import ScopedVariable
        from rafcon.core.state_elements.transition import Transition
        if isinstance(state_element, State):
            return self.remove_state(state_element.state_id, recursive=recursive, force=force, destroy=destroy)
        if isinstance(state_element, Transition):
            return self.remove_transition(state_element.transition_id, destroy=destroy)
        if isinstance(state_element, DataFlow):
            return self.remove_data_flow(state_element.data_flow_id, destroy=destroy)
        if isinstance(state_element, ScopedVariable):
            return self.remove_scoped_variable(state_element.data_port_id, destroy=destroy)
        return State.remove(self, state_element, force=force, destroy=destroy)

    def group_states(self, state_ids, scoped_variable_ids=None):
        """Moves children (and scoped variables) into a new hierarchy state, reconnecting what crossed the
        new boundary; returns the new state."""
        states = self.states
        assert all(sid in states for sid in state_ids)
        from rafcon.core.states.barrier_concurrency_state import DeciderState
        if any(isinstance(states[sid], DeciderState) for sid in state_ids):
            raise ValueError("State of type DeciderState can not be grouped.")
        scoped_variable_ids = list(scoped_variable_ids or [])
        assert all(p in self.scoped_variables for p in scoped_variable_ids)
        used = list(states) + [self.state_id]
        from rafcon.core import id_generator
        counters = (id_generator.transition_id_counter, id_generator.data_flow_id_counter)
        group, after = self._group(list(state_ids), scoped_variable_ids, state_id_generator(used_state_ids=used),
                                   None, counters)
        # the new transitions got their ids from RAFCON's process-wide counters
        id_generator.transition_id_counter, id_generator.data_flow_id_counter = after
        # RAFCON makes the group as `HierarchyState()`: the default name of the state name counter
        from rafcon.core.id_generator import generate_state_name_id
        group.name = "HierarchyState {}".format(generate_state_name_id())
        return group

    def ungroup_state(self, state_id):
        """Dissolves the hierarchy state `state_id` into this container, keeping its connections."""
        child = self._state(state_id) if isinstance(state_id, str) else None
        if child is None:
            raise AttributeError("State_id %s does not exist" % state_id)
        # RAFCON asserts that what it ungroups is a container
        assert isinstance(child, ContainerState), "ungroup_state needs a container state, %s is not one" % state_id
        from rafcon.core import id_generator
        counters = (id_generator.transition_id_counter, id_generator.data_flow_id_counter)
        id_generator.transition_id_counter, id_generator.data_flow_id_counter = self._ungroup(state_id, counters)

    def change_state_type(self, state, new_state_class):
        """Changes a child's type, keeping what the new type can hold; returns the child's new object."""
        state_id = state.state_id
        if self._state(state_id) is None:
            raise ValueError("State '{0}' with id '{1}' does not exist".format(state.name, state_id))
        return self._change_child_type(state_id, new_state_class.__name__)

    def substitute_state(self, state_id, state):
        if state_id not in self.states:
            raise ValueError("The state_id {0} to be substituted has to be in the states list of "
                             "the container state".format(state_id))
        from rafcon.core.states.barrier_concurrency_state import DeciderState
        if isinstance(self.states[state_id], DeciderState):
            raise ValueError("State of type DeciderState can not be substituted.")
        connections = [(t.from_state, t.from_outcome, t.to_state, t.to_outcome, tid)
                       for tid, t in self.transitions.items() if state_id in (t.from_state, t.to_state)]
        self.remove_state(state_id)
        state._set_state_id(state_id)
        self.add_state(state)
        for from_state, from_outcome, to_state, to_outcome, tid in connections:
            try:
                self.add_transition(from_state, from_outcome, to_state, to_outcome, tid)
            except ValueError:
                logger.warning("transition %s could not be restored after substituting state %s", tid, state_id)
        return self.states[state_id]

    # ------------------------------------------------------------------------------------------ transitions

    def check_transition_id(self, transition_id):
        if transition_id is not None:
            if self._has_connection("transition", transition_id):
                raise AttributeError("The transition id %s already exists. Cannot add transition!" % transition_id)
        else:
            transition_id = generate_transition_id()
            while self._has_connection("transition", transition_id):
                transition_id = generate_transition_id()
        return transition_id

    def add_transition(self, from_state_id, from_outcome, to_state_id, to_outcome, transition_id=None):
        """Adds a transition and returns its id. `from_state_id`/`from_outcome` None make it the start
        transition; a transition to this container's outcome `to_outcome` has this container's id as
        `to_state_id`. `ValueError` if it breaks a rule (the outcome does not exist, the outcome has a
        transition already, ...)."""
        transition_id = self.check_transition_id(transition_id)
        if from_state_id == self.state_id and from_outcome is None:
            from_state_id = None
        if to_state_id is None:
            raise ValueError("Transition invalid within state \"{0}\" (id {1}): to_state is not existing".format(
                self.name, self.state_id))
        # RAFCON compares what it is given with the ids it has: anything else is a transition that does not fit
        # (the common case, ids of the right types, is told apart without a loop)
        if not ((from_state_id is None or type(from_state_id) is str) and type(to_state_id) is str
                and (from_outcome is None or type(from_outcome) is int)
                and (to_outcome is None or type(to_outcome) is int)):
            for what, value, kind in (("from_state", from_state_id, str), ("from_outcome", from_outcome, int),
                                      ("to_state", to_state_id, str), ("to_outcome", to_outcome, int)):
                if value is not None and (not isinstance(value, kind) or isinstance(value, bool)):
                    raise ValueError("Transition invalid within state \"{0}\" (id {1}): {2} is not existing: "
                                     "{3!r}".format(self.name, self.state_id, what, value))
        return self._add_transition(from_state_id, from_outcome, to_state_id, to_outcome, transition_id)

    def remove_transition(self, transition_id, destroy=True):
        if transition_id == -1 or transition_id == -2:
            raise AttributeError("The transition_id must not be -1 (Aborted) or -2 (Preempted)")
        transitions = self.transitions
        if transition_id not in transitions:
            raise AttributeError("The transition_id %s does not exist" % str(transition_id))
        self._remove_transition(transition_id)
        removed = transitions[transition_id]
        removed.parent = None
        return removed

    def get_transition_for_outcome(self, state, outcome):
        """The transition leaving `state` through `outcome`, or None."""
        from rafcon.core.state_elements.logical_port import Outcome
        if not isinstance(state, State):
            raise TypeError("state must be of type State")
        if not isinstance(outcome, Outcome):
            raise TypeError("outcome must be of type Outcome")
        found = None
        for t in self.transitions.values():
            if t.from_state == state.state_id and t.from_outcome == outcome.outcome_id:
                found = t
        return found

    def get_state_for_transition(self, transition):
        from rafcon.core.state_elements.transition import Transition
        if not isinstance(transition, Transition):
            raise TypeError("transition must be of type Transition")
        if transition.to_state == self.state_id or transition.to_state is None:
            return self
        return self.states[transition.to_state]

    # ------------------------------------------------------------------------------------------ data flows

    def check_data_flow_id(self, data_flow_id):
        if data_flow_id is not None:
            if self._has_connection("data_flow", data_flow_id):
                raise AttributeError("The data_flow id %s already exists. Cannot add data_flow!" % data_flow_id)
        else:
            data_flow_id = generate_data_flow_id()
            while self._has_connection("data_flow", data_flow_id):
                data_flow_id = generate_data_flow_id()
        return data_flow_id

    def add_data_flow(self, from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id=None):
        """Adds a data flow and returns its id; `ValueError` if it breaks a rule (a port that does not exist,
        a port connected twice, ...)."""
        data_flow_id = self.check_data_flow_id(data_flow_id)
        for what, value, kind in (("from_state", from_state_id, str), ("from_key", from_data_port_id, int),
                                  ("to_state", to_state_id, str), ("to_key", to_data_port_id, int)):
            if not isinstance(value, kind) or isinstance(value, bool):
                raise ValueError("Data flow invalid within state \"{0}\" (id {1}): {2} is not existing: {3!r}".format(
                    self.name, self.state_id, what, value))
        return self._add_data_flow(from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id)

    def remove_data_flow(self, data_flow_id, destroy=True):
        flows = self.data_flows
        if data_flow_id not in flows:
            raise AttributeError("The data_flow_id %s does not exist" % str(data_flow_id))
        self._remove_data_flow(data_flow_id)
        removed = flows[data_flow_id]
        removed.parent = None
        return removed

    def get_data_flow_id(self, from_child_state_id, to_child_state_id):
        for df in self.data_flows.values():
            if df.from_state == from_child_state_id and df.to_state == to_child_state_id:
                return df.data_flow_id
        raise AttributeError("The requested data flow from '%s' to '%s' does not exist!" % (
            from_child_state_id, to_child_state_id))

    def remove_data_flows_with_data_port_id(self, data_port_id):
        State.remove_data_flows_with_data_port_id(self, data_port_id)
        for df_id, df in list(self.data_flows.items()):
            if (df.from_state == self.state_id and df.from_key == data_port_id) or \
                    (df.to_state == self.state_id and df.to_key == data_port_id):
                self.remove_data_flow(df_id)

    # ------------------------------------------------------------------------------------------ scoped variables

    def add_scoped_variable(self, name, data_type=None, default_value=None, scoped_variable_id=None):
        """Adds a scoped variable and returns its id; `ValueError` if its name is taken."""
        from rafcon.core.state_elements.scope import ScopedVariable
        return self._new_port("scoped", ScopedVariable, name, data_type, default_value, scoped_variable_id,
                              self.get_data_port_ids())

    def remove_scoped_variable(self, scoped_variable_id, destroy=True):
        variables = self.scoped_variables
        if scoped_variable_id not in variables:
            raise AttributeError("A scoped variable with id %s does not exist" % str(scoped_variable_id))
        self._remove_port("scoped", scoped_variable_id)
        removed = variables[scoped_variable_id]
        removed.parent = None
        return removed

    def get_scoped_variable_from_name(self, name):
        """The id of the scoped variable called `name`; `AttributeError` if there is none."""
        for sv_id, sv in self.scoped_variables.items():
            if sv.name == name:
                return sv_id
        raise AttributeError("Name %s is not in scoped_variables dictionary" % name)

    # ------------------------------------------------------------------------------------------ connections

    def get_connections_for_state(self, state_id):
        connections = {"transitions": {"internal": {}, "ingoing": {}, "outgoing": {}},
                       "data_flows": {"internal": {}, "ingoing": {}, "outgoing": {}}}
        for kind, elements, src, dst in (("transitions", self.transitions, "from_state", "to_state"),
                                         ("data_flows", self.data_flows, "from_state", "to_state")):
            for eid, e in elements.items():
                a, b = getattr(e, src), getattr(e, dst)
                if a == state_id and b == state_id:
                    connections[kind]["internal"][eid] = e
                elif b == state_id:
                    connections[kind]["ingoing"][eid] = e
                elif a == state_id:
                    connections[kind]["outgoing"][eid] = e
        return connections
