"""The library manager: initialize from LIBRARY_PATHS, the libraries tree, get_os_path_to_library,
is_library_in_libraries, get_library_instance, an unknown library (exception class)."""
import rafcon.core.singleton as core
from _helpers import Ids, setup, show, try_call, tree
from _libraries import make_libraries, rel

root = make_libraries()
setup({"mylib": root})
lm = core.library_manager


def paths(d):
    return {k: (paths(v) if isinstance(v, dict) else rel(v)) for k, v in sorted(d.items())}


show("libraries", paths(lm.libraries))
show("library root paths", {k: rel(v) for k, v in lm.library_root_paths.items()})
os_path, lib_path, lib_name = lm.get_os_path_to_library("mylib/tools", "counter")
show("get_os_path_to_library", rel(os_path), lib_path, lib_name)
show("is_library_in_libraries", lm.is_library_in_libraries("mylib", "adder"),
     lm.is_library_in_libraries("mylib/tools", "failing"), lm.is_library_in_libraries("mylib", "nope"))
inst = lm.get_library_instance("mylib", "adder")
show("get_library_instance", type(inst).__name__, inst.library_path, inst.library_name)
tree(inst, Ids(["ADDERL"]))
try_call("unknown library", lm.get_os_path_to_library, "mylib", "nope", allow_user_interaction=False)
try_call("unknown root", lm.get_os_path_to_library, "otherlib", "adder", allow_user_interaction=False)
show("library_path_and_name for os path", lm.get_library_path_and_name_for_os_path(root + "/tools/counter"))
