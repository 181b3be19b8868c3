//! A traversal stack kept inline (on the call stack), so tree queries in the step allocate
//! nothing: a balanced tree's traversal never needs more than a few dozen entries; deeper
//! ones spill into a heap vector rather than fail.

/// Last-in first-out stack of `N` inline entries, then a heap spill.
pub(crate) struct InlineStack<T: Copy + Default, const N: usize> {
    inline: [T; N],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy + Default, const N: usize> InlineStack<T, N> {
    /// A stack holding `first`.
    pub fn with(first: T) -> Self {
        let mut s = InlineStack { inline: [T::default(); N], len: 0, spill: Vec::new() };
        s.push(first);
        s
    }

    pub fn push(&mut self, x: T) {
        if self.len < N {
            self.inline[self.len] = x;
            self.len += 1;
        } else {
            self.spill.push(x);
        }
    }

    pub fn pop(&mut self) -> Option<T> {
        if let Some(x) = self.spill.pop() {
            return Some(x);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.inline[self.len])
    }
}

#[cfg(test)]
mod tests {
    use super::InlineStack;

    #[test]
    fn last_in_first_out_across_the_spill() {
        let mut s: InlineStack<usize, 3> = InlineStack::with(0);
        for k in 1..10 {
            s.push(k);
        }
        let order: Vec<usize> = std::iter::from_fn(|| s.pop()).collect();
        assert_eq!(order, (0..10).rev().collect::<Vec<_>>());
    }
}
