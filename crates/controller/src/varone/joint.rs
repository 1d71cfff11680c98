//! The three passive joints of VARONE by the names a therapist uses.

/// One of VARONE's passive joints (the kinematics' theta2, theta3, theta4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum WristJoint {
    /// theta2: forearm pronosupination, resisted magnetically.
    Pronosupination,
    /// theta3: ulnar/radial deviation, resisted by friction.
    Deviation,
    /// theta4: wrist flexion/extension, resisted by friction.
    Flexion,
}

impl WristJoint {
    /// The joints in the chain's order (index 0, 1, 2 = theta2, theta3, theta4).
    pub const ALL: [WristJoint; 3] = [
        WristJoint::Pronosupination,
        WristJoint::Deviation,
        WristJoint::Flexion,
    ];

    /// Position in `[theta2, theta3, theta4]` arrays.
    #[must_use]
    pub const fn index(self) -> usize {
        match self {
            WristJoint::Pronosupination => 0,
            WristJoint::Deviation => 1,
            WristJoint::Flexion => 2,
        }
    }

    /// The stable name used on the command line, in JSON and in logs.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            WristJoint::Pronosupination => "pronosupination",
            WristJoint::Deviation => "deviation",
            WristJoint::Flexion => "flexion",
        }
    }

    /// The joint of a stable name, if there is one.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|j| j.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_index_the_chain() {
        for (i, j) in WristJoint::ALL.into_iter().enumerate() {
            assert_eq!(WristJoint::from_name(j.name()), Some(j));
            assert_eq!(j.index(), i);
        }
        assert_eq!(WristJoint::from_name("supination"), None);
    }
}
