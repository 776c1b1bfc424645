//! Values between the engine and Python. Scalars (None, bool, int, float, str) convert directly; every
//! other Python object travels through the engine untouched as an opaque handle ([`PyHandle`]), converted
//! to plain data only when someone wants to display it.

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyFrozenSet, PyInt, PyList, PySet, PyString, PyTuple, PyType};
use rafcon_model::{DataType, Dict, Key, Opaque, OpaqueObject, Value};
use std::any::Any;
use std::sync::Arc;

/// A Python object owned by the engine's data (scoped data, history, events, global variables).
pub struct PyHandle {
    pub obj: Py<PyAny>,
}

impl std::fmt::Debug for PyHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PyHandle({})", self.repr())
    }
}

/// The dotted name of a Python type, builtins without their module (`int`, `numpy.ndarray`).
pub fn type_name(t: &Bound<'_, PyType>) -> String {
    let module = t.getattr("__module__").ok().and_then(|m| m.extract::<String>().ok()).unwrap_or_default();
    let name = t.getattr("__qualname__").ok().and_then(|m| m.extract::<String>().ok()).unwrap_or_default();
    if module.is_empty() || module == "builtins" { name } else { format!("{module}.{name}") }
}

impl OpaqueObject for PyHandle {
    fn type_name(&self) -> String {
        Python::attach(|py| type_name(&self.obj.bind(py).get_type()))
    }

    fn repr(&self) -> String {
        Python::attach(|py| {
            self.obj.bind(py).repr().map(|r| r.to_string()).unwrap_or_else(|_| "<unrepresentable object>".into())
        })
    }

    fn to_value(&self) -> Option<Value> {
        Python::attach(|py| plain_value(self.obj.bind(py), 0))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A Python object as plain data, if it is made of plain data only (for JSON output and display).
pub fn plain_value(obj: &Bound<'_, PyAny>, depth: usize) -> Option<Value> {
    if depth > 64 {
        return None;
    }
    if let Some(v) = scalar(obj) {
        return Some(v);
    }
    if let Ok(i) = obj.cast_exact::<PyInt>() {
        return Some(Value::BigInt(Arc::from(i.str().ok()?.to_string())));
    }
    let items = |it: Bound<'_, pyo3::types::PyIterator>| -> Option<Vec<Value>> {
        it.map(|x| x.ok().and_then(|x| plain_value(&x, depth + 1))).collect()
    };
    if let Ok(l) = obj.cast_exact::<PyList>() {
        return Some(Value::List(items(l.try_iter().ok()?)?));
    }
    if let Ok(t) = obj.cast_exact::<PyTuple>() {
        return Some(Value::Tuple(items(t.try_iter().ok()?)?));
    }
    if obj.cast_exact::<PySet>().is_ok() || obj.cast_exact::<PyFrozenSet>().is_ok() {
        return Some(Value::Set(items(obj.try_iter().ok()?)?));
    }
    if let Ok(d) = obj.cast_exact::<PyDict>() {
        let mut entries = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let key = if let Ok(s) = k.cast_exact::<PyString>() {
                Key::Str(s.to_string())
            } else if let Ok(i) = k.extract::<i64>()
                && k.is_exact_instance_of::<PyInt>()
            {
                Key::Int(i)
            } else {
                return None;
            };
            entries.push((key, plain_value(&v, depth + 1)?));
        }
        return Some(Value::Dict(Dict::from_entries(entries)));
    }
    None
}

/// The text of a Python string (borrowed where the ABI allows it); `None` if it holds lone surrogates.
pub fn py_str<'a>(s: &'a Bound<'_, PyString>) -> Option<std::borrow::Cow<'a, str>> {
    #[cfg(any(Py_3_10, not(Py_LIMITED_API)))]
    return s.to_str().ok().map(std::borrow::Cow::Borrowed);
    // The stable ABI of 3.9 has no borrowed UTF-8 view.
    #[cfg(not(any(Py_3_10, not(Py_LIMITED_API))))]
    return s.extract::<String>().ok().map(std::borrow::Cow::Owned);
}

/// None, bool, int (within i64), float and str of exactly these types.
fn scalar(obj: &Bound<'_, PyAny>) -> Option<Value> {
    if obj.is_none() {
        Some(Value::None)
    } else if let Ok(b) = obj.cast_exact::<PyBool>() {
        Some(Value::Bool(b.is_true()))
    } else if obj.is_exact_instance_of::<PyInt>() {
        obj.extract::<i64>().ok().map(Value::Int)
    } else if let Ok(f) = obj.cast_exact::<PyFloat>() {
        Some(Value::Float(f.value()))
    } else if let Ok(s) = obj.cast_exact::<PyString>() {
        py_str(s).map(|s| Value::Str(s.into_owned()))
    } else {
        None
    }
}

/// A Python value as an engine value: scalars directly, everything else as a handle (no copy).
pub fn from_py(obj: &Bound<'_, PyAny>) -> Value {
    scalar(obj).unwrap_or_else(|| Value::Opaque(Opaque(Arc::new(PyHandle { obj: obj.clone().unbind() }))))
}

static DEEPCOPY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `copy.deepcopy(obj)`.
pub fn deepcopy<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let f = DEEPCOPY.get_or_try_init(py, || py.import("copy")?.getattr("deepcopy").map(Bound::unbind))?;
    f.bind(py).call1((obj,))
}

/// The Python type object named by a port type (`int`, `numpy.ndarray`), if it can be imported.
pub fn resolve_type<'py>(py: Python<'py>, t: &DataType) -> Option<Bound<'py, PyAny>> {
    let name = t.name();
    if name == "NoneType" {
        return Some(py.None().into_bound(py).get_type().into_any());
    }
    match name.rsplit_once('.') {
        None => py.import("builtins").ok()?.getattr(name).ok(),
        Some((module, attr)) => py.import(module).ok()?.getattr(attr).ok(),
    }
}

/// An engine value as a fresh Python object. Handles are deep-copied when `copy` is set (RAFCON hands
/// every state deep copies of data-flow values).
pub fn to_py<'py>(py: Python<'py>, v: &Value, copy: bool) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::None => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::BigInt(s) => py.import("builtins")?.getattr("int")?.call1((&**s,))?,
        Value::Float(f) => PyFloat::new(py, *f).into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::List(items) => {
            let l = PyList::empty(py);
            for i in items {
                l.append(to_py(py, i, copy)?)?;
            }
            l.into_any()
        }
        Value::Numbers(n) => {
            let l = PyList::empty(py);
            for i in n.iter() {
                l.append(to_py(py, &i, copy)?)?;
            }
            l.into_any()
        }
        Value::Tuple(items) => {
            let v: Vec<Bound<'py, PyAny>> = items.iter().map(|i| to_py(py, i, copy)).collect::<PyResult<_>>()?;
            PyTuple::new(py, v)?.into_any()
        }
        Value::Set(items) => {
            let s = PySet::empty(py)?;
            for i in items {
                s.add(to_py(py, i, copy)?)?;
            }
            s.into_any()
        }
        Value::Dict(d) => {
            let out = PyDict::new(py);
            for (k, v) in d.iter() {
                match k {
                    Key::Int(i) => out.set_item(i, to_py(py, v, copy)?)?,
                    Key::Str(s) => out.set_item(s, to_py(py, v, copy)?)?,
                }
            }
            out.into_any()
        }
        Value::Type(t) => match resolve_type(py, t) {
            Some(t) => t,
            None => PyString::new(py, t.name()).into_any(),
        },
        Value::Object(o) => {
            // A jsonconversion object the model kept as fields (e.g. a numpy array with `items`): rebuild
            // what can be rebuilt, else hand over the fields as a dict.
            let fields = PyDict::new(py);
            for (k, v) in &o.fields {
                fields.set_item(k, to_py(py, v, copy)?)?;
            }
            if o.qualname == "numpy.ndarray"
                && let Some(items) = fields.get_item("items")?
                && let Ok(np) = py.import("numpy")
            {
                np.getattr("array")?.call1((items,))?
            } else {
                fields.into_any()
            }
        }
        Value::Opaque(o) => match o.0.as_any().downcast_ref::<PyHandle>() {
            Some(h) if copy => deepcopy(h.obj.bind(py))?,
            Some(h) => h.obj.bind(py).clone(),
            None => PyString::new(py, &o.0.repr()).into_any(),
        },
    })
}
