//! Long lists of numbers stored packed: a default value that is a list of millions of ints takes 4 or 8
//! bytes per item instead of a [`Value`] (32 bytes) each.

use super::Value;

/// Lists at least this long are packed when all their items are ints (or all floats).
pub const PACKED_MIN: usize = 4096;

/// A Python list of ints that fit `i64` or of floats, stored packed. It is a `list` like
/// [`Value::List`], and equal to the list of the same items; only decoding long JSON arrays makes one.
#[derive(Clone, Debug)]
pub enum Numbers {
    /// Ints that all fit `i32`.
    Small(Vec<i32>),
    Ints(Vec<i64>),
    Floats(Vec<f64>),
}

impl Numbers {
    /// The items as packed numbers, if they all are ints (not bools) or all floats.
    pub fn pack(items: &[Value]) -> Option<Numbers> {
        let mut n = match items.first()? {
            Value::Int(_) => Numbers::Small(Vec::with_capacity(items.len())),
            Value::Float(_) => Numbers::Floats(Vec::with_capacity(items.len())),
            _ => return None,
        };
        for v in items {
            if !n.push(v) {
                return None;
            }
        }
        Some(n)
    }

    /// Appends `v` if it is a number of this list's kind (ints widen to `i64` when needed); `false` if not.
    pub fn push(&mut self, v: &Value) -> bool {
        match (&mut *self, v) {
            (Numbers::Small(s), Value::Int(i)) => match i32::try_from(*i) {
                Ok(small) => s.push(small),
                Err(_) => {
                    let mut wide: Vec<i64> = Vec::with_capacity(s.capacity());
                    wide.extend(s.iter().map(|x| i64::from(*x)));
                    wide.push(*i);
                    *self = Numbers::Ints(wide);
                }
            },
            (Numbers::Ints(s), Value::Int(i)) => s.push(*i),
            (Numbers::Floats(s), Value::Float(f)) => s.push(*f),
            _ => return false,
        }
        true
    }

    /// Room for `n` more items.
    pub fn reserve(&mut self, n: usize) {
        match self {
            Numbers::Small(s) => s.reserve_exact(n),
            Numbers::Ints(s) => s.reserve_exact(n),
            Numbers::Floats(s) => s.reserve_exact(n),
        }
    }

    pub fn shrink_to_fit(&mut self) {
        match self {
            Numbers::Small(s) => s.shrink_to_fit(),
            Numbers::Ints(s) => s.shrink_to_fit(),
            Numbers::Floats(s) => s.shrink_to_fit(),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Numbers::Small(s) => s.len(),
            Numbers::Ints(s) => s.len(),
            Numbers::Floats(s) => s.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Item `i` as a value.
    pub fn get(&self, i: usize) -> Option<Value> {
        match self {
            Numbers::Small(s) => s.get(i).map(|x| Value::Int(i64::from(*x))),
            Numbers::Ints(s) => s.get(i).map(|x| Value::Int(*x)),
            Numbers::Floats(s) => s.get(i).map(|x| Value::Float(*x)),
        }
    }

    /// The items as values.
    pub fn iter(&self) -> impl Iterator<Item = Value> + '_ {
        (0..self.len()).filter_map(|i| self.get(i))
    }

    /// The list unpacked.
    pub fn to_values(&self) -> Vec<Value> {
        self.iter().collect()
    }
}

impl PartialEq for Numbers {
    /// Item by item as [`Value`] compares them (floats bitwise), whatever the packing.
    fn eq(&self, other: &Numbers) -> bool {
        self.len() == other.len() && self.iter().zip(other.iter()).all(|(a, b)| a == b)
    }
}

/// An item of a list being built: a [`Value`], or a node of a JSON tree.
pub trait ListItem: Sized {
    /// The item as a number (`Value::Int` or `Value::Float`), if it is one.
    fn number(&self) -> Option<Value>;
    /// A number as an item.
    fn from_number(v: Value) -> Self;
}

impl ListItem for Value {
    fn number(&self) -> Option<Value> {
        matches!(self, Value::Int(_) | Value::Float(_)).then(|| self.clone())
    }
    fn from_number(v: Value) -> Value {
        v
    }
}

/// Collects the items of a list as a parser reads them, packing them (see [`Numbers`]) once the list is
/// long and while they are all numbers of one kind.
pub struct ListBuilder<T> {
    items: Vec<T>,
    packed: Option<Numbers>,
}

impl<T: ListItem> Default for ListBuilder<T> {
    fn default() -> Self {
        ListBuilder { items: Vec::new(), packed: None }
    }
}

impl<T: ListItem> ListBuilder<T> {
    pub fn len(&self) -> usize {
        self.packed.as_ref().map_or(self.items.len(), Numbers::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Room for `n` more items.
    pub fn reserve(&mut self, n: usize) {
        match &mut self.packed {
            Some(p) => p.reserve(n),
            None => self.items.reserve_exact(n),
        }
    }

    pub fn push(&mut self, v: T) {
        if let Some(p) = &mut self.packed {
            match v.number() {
                Some(n) if p.push(&n) => return,
                _ => {
                    // Not all numbers of one kind after all: back to items.
                    self.items = p.iter().map(T::from_number).collect();
                    self.packed = None;
                }
            }
        }
        self.items.push(v);
        if self.items.len() == PACKED_MIN {
            let numbers: Option<Vec<Value>> = self.items.iter().map(ListItem::number).collect();
            if let Some(mut p) = numbers.as_deref().and_then(Numbers::pack) {
                p.reserve(self.items.capacity() - self.items.len());
                self.packed = Some(p);
                self.items = Vec::new();
            }
        }
    }

    /// The list: packed, or its items (their vector cut to its length).
    pub fn finish(self) -> Result<Numbers, Vec<T>> {
        match self.packed {
            Some(mut p) => {
                p.shrink_to_fit();
                Ok(p)
            }
            None => {
                let mut items = self.items;
                items.shrink_to_fit();
                Err(items)
            }
        }
    }
}

/// Whether a list of values and a packed list hold the same items.
pub fn same_items(list: &[Value], n: &Numbers) -> bool {
    list.len() == n.len() && list.iter().zip(n.iter()).all(|(a, b)| *a == b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_homogeneous_number_lists_pack_and_ints_widen_as_needed() {
        let ints = vec![Value::Int(1), Value::Int(-2)];
        let mut n = Numbers::pack(&ints).unwrap();
        assert!(matches!(n, Numbers::Small(_)));
        assert!(n.push(&Value::Int(1 << 40)));
        assert!(matches!(n, Numbers::Ints(_)));
        assert_eq!(n.to_values(), vec![Value::Int(1), Value::Int(-2), Value::Int(1 << 40)]);
        assert!(!n.push(&Value::Float(1.0)), "a float in a list of ints");
        assert!(Numbers::pack(&[Value::Int(1), Value::Bool(true)]).is_none(), "a bool is no int here");
        assert!(Numbers::pack(&[Value::Float(0.5), Value::Int(1)]).is_none());
        assert!(Numbers::pack(&[Value::Float(f64::NAN)]).unwrap() == Numbers::Floats(vec![f64::NAN]));
        assert!(same_items(&ints, &Numbers::Ints(vec![1, -2])));
    }

    #[test]
    fn a_builder_packs_long_number_lists_and_unpacks_them_at_the_first_other_item() {
        let mut b = ListBuilder::default();
        for i in 0..PACKED_MIN as i64 + 10 {
            b.push(Value::Int(i));
        }
        let packed = b.finish().expect("packed");
        assert_eq!(packed.len(), PACKED_MIN + 10);
        let mut b = ListBuilder::default();
        for i in 0..PACKED_MIN as i64 + 10 {
            b.push(Value::Int(i));
        }
        b.push(Value::str("x"));
        let items = b.finish().expect_err("a string among the ints");
        assert_eq!(items.len(), PACKED_MIN + 11);
        assert_eq!(items[5], Value::Int(5));
        assert_eq!(items[PACKED_MIN + 10], Value::str("x"));
        let mut b = ListBuilder::default();
        b.push(Value::Int(1));
        assert_eq!(b.finish().expect_err("short lists stay items"), vec![Value::Int(1)]);
    }
}
