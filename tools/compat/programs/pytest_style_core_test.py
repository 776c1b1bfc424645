"""Written the way a RAFCON user writes a pytest test of the core (test functions with asserts, a setup and a
teardown); run as a script, it prints which tests passed."""
import rafcon.core.singleton as core
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage


def setup_function():
    from rafcon.core.config import global_config
    global_config.set_config_value("LIBRARY_PATHS", {})
    core.library_manager.initialize()
    core.state_machine_manager.delete_all_state_machines()


def teardown_function():
    core.state_machine_execution_engine.stop()
    core.state_machine_execution_engine.join(5)
    gvm = core.global_variable_manager
    for key in list(gvm.get_all_keys()):
        gvm.delete_variable(key)


def create_machine():
    root = HierarchyState("test root", state_id="TESTRT")
    root.add_input_data_port("a", "float", 2.0)
    root.add_output_data_port("b", "float", 0.0)
    square = ExecutionState("square", state_id="SQUARE")
    square.add_input_data_port("a", "float")
    square.add_output_data_port("b", "float")
    square.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                          "    outputs['b'] = inputs['a'] ** 2\n"
                          "    gvm.set_variable('squared', True)\n"
                          "    return 0\n")
    root.add_state(square)
    root.set_start_state(square)
    root.add_transition("SQUARE", 0, "TESTRT", 0)
    root.add_data_flow("TESTRT", 0, "SQUARE", 0)
    root.add_data_flow("SQUARE", 1, "TESTRT", 1)
    return StateMachine(root)


def test_run_built_machine():
    sm = create_machine()
    core.state_machine_manager.add_state_machine(sm)
    core.state_machine_execution_engine.start(sm.state_machine_id)
    core.state_machine_execution_engine.join()
    assert sm.root_state.final_outcome.outcome_id == 0
    assert sm.root_state.output_data["b"] == 4.0
    assert core.global_variable_manager.get_variable("squared") is True


def test_saved_machine_runs_the_same():
    storage.save_state_machine_to_path(create_machine(), "saved", delete_old_state_machine=True)
    sm = storage.load_state_machine_from_path("saved")
    core.state_machine_manager.add_state_machine(sm)
    core.state_machine_execution_engine.start(sm.state_machine_id)
    core.state_machine_execution_engine.join()
    assert sm.root_state.output_data["b"] == 4.0
    assert [type(i).__name__ for i in sm.execution_histories[0]] == [
        "StateMachineStartItem", "CallItem", "CallItem", "ReturnItem", "ReturnItem"]


def test_invalid_transition_is_refused():
    sm = create_machine()
    try:
        sm.root_state.add_transition("SQUARE", 0, "TESTRT", -1)
    except ValueError:
        pass
    else:
        raise AssertionError("an outcome connected twice was accepted")
    assert len(sm.root_state.transitions) == 2


if __name__ == "__main__":
    for name, test in sorted((n, f) for n, f in globals().items() if n.startswith("test_")):
        setup_function()
        try:
            test()
            print(name, "passed")
        except AssertionError as e:
            print(name, "FAILED", e)
        finally:
            teardown_function()
