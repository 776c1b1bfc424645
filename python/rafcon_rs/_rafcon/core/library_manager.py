"""`rafcon.core.library_manager`: `LibraryManager`, the library roots library states resolve against:
`LIBRARY_PATHS` of `global_config` and `RAFCON_LIBRARY_PATH`, mounted by `initialize()` (none before, as in
RAFCON)."""

import os
from collections import OrderedDict

from rafcon_rs import _native
from rafcon.core.custom_exceptions import LibraryNotFoundException
from rafcon.utils import log

logger = log.get_logger(__name__)


class LibraryManager(object):
    _instance = None

    @classmethod
    def instance(cls):
        if cls._instance is None:
            cls._instance = cls()
        return cls._instance

    def __init__(self):
        self._libraries = OrderedDict()
        self._library_root_paths = OrderedDict()
        self._show_dialog = False
        self._open_group_of_state_machines = False
        self._skip_all_broken_libraries = False
        self._loaded_folders = set()

    def initialize(self):
        """Mounts the roots of `LIBRARY_PATHS` (its folders expanded as RAFCON expands them) and of
        `RAFCON_LIBRARY_PATH`, and lists their libraries."""
        self._loaded_folders = set()
        from rafcon.core.config import global_config
        roots = global_config.get_config_value("LIBRARY_PATHS") or {}
        if not os.environ.get("RAFCON_LIB_PATH"):
            from rafcon_rs import _package_libraries
            folder = _package_libraries()
            if folder:
                os.environ["RAFCON_LIB_PATH"] = folder
        warnings = _native.set_library_roots([(str(k), str(v)) for k, v in roots.items()])
        for _, message in warnings:
            logger.warning(message)
        self._read()

    def _read(self):
        self._library_root_paths = OrderedDict(_native.library_roots())
        libraries = OrderedDict()
        for library_path, library_name, folder in _native.libraries():
            parts = library_path.split("/")
            node = libraries
            for p in parts:
                node = node.setdefault(p, OrderedDict())
            node[library_name] = folder
        self._libraries = OrderedDict(sorted(libraries.items()))

    def refresh_libraries(self):
        _native.refresh_libraries()
        self.initialize()

    def clean_loaded_libraries(self):
        self._loaded_folders = set()
        _native.refresh_libraries()

    def prepare_destruction(self):
        pass

    @property
    def libraries(self):
        """Root key → (category →)* library name → folder."""
        return self._libraries

    @libraries.setter
    def libraries(self, libraries):
        if not isinstance(libraries, dict):
            raise TypeError("libraries must be of type dict")
        self._libraries = libraries

    @property
    def library_root_paths(self):
        return self._library_root_paths

    def get_os_path_to_library(self, library_path, library_name, allow_user_interaction=True):
        """(folder, library_path, library_name) of a library; `LibraryNotFoundException` if there is none."""
        if library_path.startswith(os.sep) or library_path.endswith(os.sep) or os.sep + os.sep in library_path:
            raise LibraryNotFoundException("A library_path is not considered to start or end with {2} or to have two "
                                           "path separators {2}{2} in a row like '{0}' with library name {1}"
                                           "".format(library_path, library_name, os.sep))
        if not _native.library_roots():
            raise LibraryNotFoundException("There are no libraries registered")
        try:
            folder = _native.library_folder(library_path, library_name)
        except LookupError as e:
            raise LibraryNotFoundException(str(e))
        return folder, library_path, library_name

    def is_library_in_libraries(self, library_path, library_name):
        try:
            _native.library_folder(library_path, library_name)
            return True
        except LookupError:
            return False

    def _loaded(self, lib_os_path):
        """Notes a library folder a library state has loaded. RAFCON compat: RAFCON's library manager loads each
        library folder once, as a `StateMachine`, which takes a state machine id."""
        if lib_os_path is not None and lib_os_path not in self._loaded_folders:
            from rafcon.core.id_generator import generate_state_machine_id
            self._loaded_folders.add(lib_os_path)
            generate_state_machine_id()

    def get_library_state_copy_instance(self, lib_os_path):
        from rafcon.core.storage import storage
        sm = storage.load_state_machine_from_path(lib_os_path)
        return sm.version, sm.root_state

    def get_library_instance(self, library_path, library_name):
        """A new `LibraryState` of the library."""
        from rafcon.core.states.library_state import LibraryState
        if not self.is_library_in_libraries(library_path, library_name):
            logger.warning("Library manager will not create a library instance which is not in the mounted "
                           "libraries.")
            return None
        return LibraryState(library_path, library_name, "0.1")

    def get_library_path_and_name_for_os_path(self, path):
        path = os.path.realpath(path)
        for library_path, library_name, folder in _native.libraries():
            if os.path.realpath(folder) == path:
                return library_path, library_name
        return None, None

    def is_os_path_within_library_root_paths(self, path):
        path = os.path.realpath(path)
        return any(path.startswith(os.path.realpath(p)) for p in self._library_root_paths.values())

    def remove_library_from_file_system(self, library_path, library_name):
        import shutil
        folder, _, _ = self.get_os_path_to_library(library_path, library_name)
        shutil.rmtree(folder)
        self.refresh_libraries()

    show_dialog = property(lambda self: self._show_dialog, lambda self, v: setattr(self, "_show_dialog", v))
    open_group_of_state_machines = property(lambda self: self._open_group_of_state_machines,
                                            lambda self, v: setattr(self, "_open_group_of_state_machines", v))
    skip_all_broken_libraries = property(lambda self: self._skip_all_broken_libraries,
                                         lambda self, v: setattr(self, "_skip_all_broken_libraries", v))
