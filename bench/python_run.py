#!/usr/bin/env python3
"""Running a workload folder of ../shared/bench from Python with rafcon-rs: `native` (`rafcon_rs.load(DIR).run()`)
or `compat` (RAFCON's headless recipe through `import rafcon_rs.compat`: load with `storage`, register with the
machine manager, `state_machine_execution_engine.start()` and `join()`). Prints one JSON line as
../shared/bench/README.md section 5 describes (`engine`, `workload`, `states_executed`, `load_s`, `exec_s`,
`us_per_state`, `outcome`, `output`, `correct`, `status`); `exec_s` is the wall time of the call that runs the
machine, as the program sees it (`run()`, or `start()` until `join()` returned), and `engine_exec_s` the engine's
own (start until the root finished; `native` only). bench/run_cost.py runs it next to `rafcon run`.

    VENV/bin/python bench/python_run.py native /dev/shm/wl/chain-10000
    VENV/bin/python bench/python_run.py compat /dev/shm/wl/chain-10000
"""
import json
import os
import sys
import time


def main():
    mode, folder = sys.argv[1], sys.argv[2]
    manifest = {}
    if os.path.exists(os.path.join(folder, "bench_manifest.json")):
        with open(os.path.join(folder, "bench_manifest.json")) as f:
            manifest = json.load(f)
    port = manifest.get("output_port", "y")
    line = {"engine": "rafcon-rs-python-" + mode, "workload": manifest.get("name", os.path.basename(folder)),
            "status": "ok", "error": None}
    if mode == "native":
        import rafcon_rs
        t0 = time.perf_counter()
        sm = rafcon_rs.load(folder, keep_history=False)
        t1 = time.perf_counter()
        result = sm.run()
        t2 = time.perf_counter()
        line.update(states_executed=result.states_executed, outcome=result.outcome.name,
                    output=result.outputs.get(port), engine_exec_s=result.exec_s)
    elif mode == "compat":
        import rafcon_rs.compat  # noqa: F401
        import logging
        logging.getLogger("rafcon").setLevel(logging.WARNING)
        from rafcon.core.storage import storage
        import rafcon.core.singleton as core
        t0 = time.perf_counter()
        sm = storage.load_state_machine_from_path(folder)
        t1 = time.perf_counter()
        core.state_machine_manager.add_state_machine(sm)
        core.state_machine_execution_engine.start(sm.state_machine_id)
        core.state_machine_execution_engine.join()
        t2 = time.perf_counter()
        root = sm.root_state
        history = sm.execution_histories[-1]
        calls = sum(1 for item in _items(history) if type(item).__name__ == "CallItem")
        line.update(states_executed=calls, outcome=root.final_outcome.name if root.final_outcome else None,
                    output=root.output_data.get(port))
    else:
        sys.exit("mode: native or compat")
    line.update(load_s=round(t1 - t0, 6), exec_s=round(t2 - t1, 6),
                us_per_state=round((t2 - t1) / line["states_executed"] * 1e6, 3))
    expected = manifest.get("expected_output")
    line["correct"] = (line["outcome"] == manifest.get("expected_outcome", line["outcome"])
                       and (expected is None or line["output"] == expected)
                       and line["states_executed"] == manifest.get("states_expected_executed",
                                                                   line["states_executed"]))
    print(json.dumps(line), flush=True)


def _items(history):
    """Every item of an in-memory execution history, concurrency branches included."""
    for item in list(history):
        yield item
        for branch in getattr(item, "execution_histories", ()):
            for sub in _items(branch):
                yield sub


if __name__ == "__main__":
    main()
