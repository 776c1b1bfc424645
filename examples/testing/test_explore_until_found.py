"""`explore_until_found` tested as a user tests a machine: a robot explores a simulated arena for a red ball
while a timer runs (a preemptive concurrency state `search or time out`), then grasps the ball or gives up.

Run: `pytest examples/testing` in an environment where rafcon-rs is installed (`pip install .`)."""

import rafcon_rs

LONG_ENOUGH = 3600.0  # a time limit the search always beats: the timer is the branch that gets preempted


def returns(result, name):
    """The outcome names of the return items of the state called `name`, in the order it returned."""
    return [r["outcome_name"] for r in result.history
            if r["item_type"] == "ReturnItem" and r["state_name"] == name and r["call_type"] == "EXECUTE"]


def test_the_ball_is_found_and_grasped_when_time_allows(machine):
    result = machine.run(inputs={"time_limit": LONG_ENOUGH, "seed": 7}, timeout=60)
    assert result.outcome.name == "success"
    assert result.outputs["ball_at"] == (13, 4)
    assert result.outputs["steps"] == 105
    assert result.global_variables.get("ball_grasped") is True


def test_the_states_that_ran_are_the_search_then_the_grasp(machine):
    result = machine.run(inputs={"time_limit": LONG_ENOUGH, "seed": 7}, timeout=60)
    ran = set(result.state_names)
    assert {"search or time out", "Search", "Explore", "Make world", "Move", "Look for a red ball", "Timer",
            "Grasp the ball"} <= ran
    assert "Report failure" not in ran
    assert result.state_names.count("Move") == result.outputs["steps"], "one move per step"
    assert result.state_names.index("Grasp the ball") > result.state_names.index("Look for a red ball")


def test_the_search_winning_preempts_the_timer(machine):
    result = machine.run(inputs={"time_limit": LONG_ENOUGH, "seed": 7}, timeout=60)
    assert returns(result, "Search") == ["found"]
    assert returns(result, "Timer") == ["preempted"]
    assert "Stop the motors" not in result.state_names, "the search's preemption handler runs only if it loses"


def test_a_breakpoint_holds_the_run_before_the_grasp_until_it_is_resumed(machine):
    execution = machine.start(inputs={"time_limit": LONG_ENOUGH, "seed": 7},
                              breakpoints=["find the red ball/Grasp the ball"])
    assert execution.wait_for_hold(30)
    assert execution.holds == [("FINDRB/GRASPS", True)]
    assert execution.mode == "PAUSED"
    assert not rafcon_rs.global_variables().variable_exist("ball_grasped"), "the grasp has not run yet"
    execution.resume()
    result = execution.wait(30)
    assert result.outcome.name == "success"
    assert result.global_variables.get("ball_grasped") is True


def test_stopping_the_machine_during_the_search_runs_its_preemption_handler(machine):
    execution = machine.start(inputs={"time_limit": LONG_ENOUGH, "seed": 7},
                              breakpoints=["find the red ball/search or time out/Search/Explore/Move"])
    assert execution.wait_for_hold(30), "the run holds before the first move"
    execution.stop()
    result = execution.wait(30)
    assert result.outcome.name == "preempted"
    assert "Stop the motors" in result.state_names, "the preemption handler ran"
    assert returns(result, "Stop the motors") == ["success"], "the handler is not preempted by the stop it handles"
    assert result.global_variables.get("motors_stopped") is True
    assert "Grasp the ball" not in result.state_names
