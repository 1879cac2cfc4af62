//! Saving and restoring the evolving state of a law or the plant as a flat list of numbers:
//! what FMU state serialization and log replay need, with no pointer ever copied.

/// A saved state that does not fit the law or plant it is restored into.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Not as many numbers as the configuration's state holds.
    #[error("state has {got} numbers, this configuration needs {expected}")]
    Length {
        /// How many the configuration needs.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A number that is NaN or infinite.
    #[error("state number {index} is not finite ({value})")]
    NotFinite {
        /// Its position in the list.
        index: usize,
        /// The number.
        value: f64,
    },
}

/// The evolving state of `law` as a flat list of numbers (see [`StateVisit`]).
pub fn state_words(law: &impl StateVisit) -> Vec<f64> {
    let mut copy = law.clone();
    let mut words = Vec::new();
    copy.visit(&mut |x| words.push(*x));
    words
}

/// Restores what [`state_words`] saved; on error nothing is changed.
pub fn set_state_words(law: &mut impl StateVisit, words: &[f64]) -> Result<(), StateError> {
    let expected = state_words(law).len();
    if words.len() != expected {
        return Err(StateError::Length {
            expected,
            got: words.len(),
        });
    }
    if let Some((index, &value)) = words.iter().enumerate().find(|(_, w)| !w.is_finite()) {
        return Err(StateError::NotFinite { index, value });
    }
    let mut it = words.iter();
    law.visit(&mut |x| *x = *it.next().expect("length checked"));
    Ok(())
}

/// Anything whose evolving state can be visited number by number: a law, the plant.
pub trait StateVisit: Clone {
    /// Calls `f` on every number of the evolving state, always in the same order.
    fn visit(&mut self, f: &mut dyn FnMut(&mut f64));
}
