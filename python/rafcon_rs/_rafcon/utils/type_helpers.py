"""`rafcon.utils.type_helpers`: port types from their names and string values converted to a port type, as
RAFCON converts them (the same results and the same exception classes)."""

import builtins
from inspect import isclass
from pydoc import ErrorDuringImport, locate


def convert_string_to_type(string_value):
    """The type a name stands for (`"int"` → `int`, `"numpy.ndarray"`); a type is returned as it is.
    `ValueError` for a name that is no type."""
    if string_value in ["None", "NoneType"]:
        return type(None)
    if isinstance(string_value, type) or isclass(string_value):
        return string_value
    if not isinstance(string_value, str):
        raise ValueError("Unknown type '{0}'".format(string_value))
    found = getattr(builtins, string_value, None)
    if type(found) is type:
        return found
    try:
        found = locate(string_value)
    except ErrorDuringImport as e:
        raise ValueError("Unknown type '{0}'".format(e))
    if type(found) is type or isclass(found):
        return found
    raise ValueError("Unknown type '{0}'".format(string_value))


def convert_string_value_to_type_value(string_value, data_type):
    """A string default converted to `data_type` (a `$name` global variable reference stays a string);
    `AttributeError` if it cannot be."""
    from ast import literal_eval
    try:
        if len(string_value) > 1 and string_value[0] == "$":
            return str(string_value)
        if data_type in (str, type(None)):
            return str(string_value)
        if data_type == int:
            return int(string_value)
        if data_type == float:
            return float(string_value)
        if data_type == bool:
            return bool(literal_eval(string_value))
        if data_type in (list, dict, tuple):
            value = literal_eval(string_value)
            if type(value) != data_type:
                raise ValueError("Invalid syntax: {0}".format(string_value))
            return value
        if data_type == object:
            try:
                return literal_eval(string_value)
            except (ValueError, SyntaxError):
                return literal_eval('"' + string_value + '"')
        if isinstance(data_type, type) or isclass(data_type):
            return data_type(string_value)
        raise ValueError("No conversion from string '{0}' to data type '{1}' defined".format(string_value, data_type))
    except (ValueError, SyntaxError, TypeError) as e:
        raise AttributeError("Can't convert '{0}' to type '{1}': {2}".format(
            string_value, getattr(data_type, "__name__", data_type), e))


def type_inherits_of_type(inheriting_type, base_type):
    """Whether `inheriting_type` is `base_type` or derives from it along single inheritance."""
    if inheriting_type == base_type:
        return True
    if len(getattr(inheriting_type, "__bases__", ())) != 1:
        return False
    return type_inherits_of_type(inheriting_type.__bases__[0], base_type)
