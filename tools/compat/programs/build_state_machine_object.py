"""StateMachine objects: ids, root_state, get_state_by_path (nested, library inner states, unknown paths),
file_system_path before and after saving, marked_dirty, the root's parent."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import setup, show, try_call
from _libraries import make_libraries

setup({"mylib": make_libraries()})
root = HierarchyState("root", state_id="ROOTSM")
inner = HierarchyState("inner", state_id="INNERX")
leaf = ExecutionState("leaf", state_id="LEAFXX")
inner.add_state(leaf)
root.add_state(inner)
root.add_state(LibraryState("mylib/tools", "counter", name="lib", state_id="LIBSTA"))
sm = StateMachine(root)
show("id", sm.state_machine_id, "root", sm.root_state is root, "file_system_path", sm.file_system_path)
for path in ("ROOTSM", "ROOTSM/INNERX", "ROOTSM/INNERX/LEAFXX", "ROOTSM/LIBSTA", "ROOTSM/LIBSTA/COUNTL",
             "ROOTSM/LIBSTA/COUNTL/INCREM", "ROOTSM/NOPEXX", "OTHERX"):
    st = try_call("get_state_by_path %s" % path, lambda p=path: (lambda s: s and (type(s).__name__, s.name))(
        sm.get_state_by_path(p)))
show("leaf path", leaf.get_path(), "by name", leaf.get_path(by_name=True), "appendix", leaf.get_path("x"))
inc = root.states["LIBSTA"].state_copy.states["INCREM"]
show("library inner path", inc.get_path(), "by name", inc.get_path(by_name=True))
show("library inner get_state_machine is sm", inc.get_state_machine() is sm, "leaf's", leaf.get_state_machine() is sm)
show("marked_dirty", sm.marked_dirty)
storage.save_state_machine_to_path(sm, "saved_sm")
show("after save: file_system_path", os.path.basename(sm.file_system_path), "marked_dirty", sm.marked_dirty)
leaf.name = "renamed leaf"
show("after edit: marked_dirty", sm.marked_dirty)
sm2 = StateMachine(HierarchyState("second", state_id="SECOND"))
show("second id", sm2.state_machine_id)
