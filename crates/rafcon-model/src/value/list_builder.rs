//! Building lists as parsers read them: [`ListBuilder`] packs long lists of numbers into [`Numbers`]
//! (8 bytes per item instead of a [`Value`]'s 32).

use super::dynamic::{Numbers, PACKED_MIN, Value};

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

#[cfg(test)]
mod tests {
    use super::super::dynamic::same_items;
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
