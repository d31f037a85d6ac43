//! Serde for scratch buffers: matrices and vectors an agent reuses within one call (tapes,
//! minibatches, gradients) whose contents are always overwritten before they are read.
//!
//! A checkpoint must hold everything that determines a run's future and
//! nothing else, so a scratch buffer is written as its shape alone and read back as zeros of
//! that shape. The kill-and-resume tests are what check that a buffer marked scratch really
//! is one: a buffer whose old contents mattered would make the resumed run differ.

use nalgebra::{DMatrix, Scalar};
use num_traits::Zero;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `#[serde(with = "crate::scratch::matrix")]`: a scratch matrix, kept as `(rows, columns)`.
pub mod matrix {
    use super::{DMatrix, Deserialize, Deserializer, Scalar, Serialize, Serializer, Zero};

    pub fn serialize<T: Scalar, S: Serializer>(m: &DMatrix<T>, serializer: S) -> Result<S::Ok, S::Error> {
        (m.nrows(), m.ncols()).serialize(serializer)
    }

    pub fn deserialize<'de, T: Scalar + Zero, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<DMatrix<T>, D::Error> {
        let (rows, cols) = <(usize, usize)>::deserialize(deserializer)?;
        Ok(DMatrix::zeros(rows, cols))
    }
}

/// `#[serde(with = "crate::scratch::vec")]`: a scratch vector, kept as its length.
pub mod vec {
    use super::{Deserialize, Deserializer, Serialize, Serializer, Zero};

    pub fn serialize<T, S: Serializer>(v: &[T], serializer: S) -> Result<S::Ok, S::Error> {
        v.len().serialize(serializer)
    }

    pub fn deserialize<'de, T: Zero + Clone, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Vec<T>, D::Error> {
        let len = usize::deserialize(deserializer)?;
        Ok(vec![T::zero(); len])
    }
}

/// `#[serde(with = "crate::scratch::vecs")]`: scratch vectors of one array, kept as lengths.
pub mod vecs {
    use super::{Deserialize, Deserializer, Serialize, Serializer, Zero};

    pub fn serialize<T, S: Serializer, const N: usize>(
        vs: &[Vec<T>; N],
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        vs.iter().map(Vec::len).collect::<Vec<_>>().serialize(serializer)
    }

    pub fn deserialize<'de, T: Zero + Clone, D: Deserializer<'de>, const N: usize>(
        deserializer: D,
    ) -> Result<[Vec<T>; N], D::Error> {
        let lens = Vec::<usize>::deserialize(deserializer)?;
        let got = lens.len();
        <[usize; N]>::try_from(lens)
            .map(|lens| lens.map(|len| vec![T::zero(); len]))
            .map_err(|_| serde::de::Error::invalid_length(got, &"one length per vector"))
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    use super::DMatrix;

    #[derive(Serialize, Deserialize)]
    struct Holder {
        #[serde(with = "super::matrix")]
        m: DMatrix<f32>,
        #[serde(with = "super::vec")]
        v: Vec<f32>,
    }

    #[test]
    fn scratch_keeps_shapes_and_drops_contents() {
        let holder = Holder { m: DMatrix::from_element(3, 2, 7.0), v: vec![1.0, 2.0] };
        let json = serde_json::to_string(&holder).unwrap();
        assert_eq!(json, r#"{"m":[3,2],"v":2}"#);
        let back: Holder = serde_json::from_str(&json).unwrap();
        assert_eq!(back.m, DMatrix::zeros(3, 2));
        assert_eq!(back.v, vec![0.0, 0.0]);
    }
}
