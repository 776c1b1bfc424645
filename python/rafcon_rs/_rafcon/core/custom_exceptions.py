"""`rafcon.core.custom_exceptions`: RAFCON's exception classes."""


class LibraryNotFoundException(Exception):
    pass


class LibraryNotFoundSkipException(Exception):
    pass


class RecoveryModeException(ValueError):
    def __init__(self, message, do_delete_item):
        super(RecoveryModeException, self).__init__(message)
        self.do_delete_item = do_delete_item
