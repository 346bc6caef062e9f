//! The names of every option, in one place: configuration files, the Python
//! API and error messages all spell an option as it is listed here.

use crate::ds::{Contact, Mode};
use crate::error::{invalid, Error};
use crate::nac::{CriticKind, Exploration, LearnMode, StepRule, Stop};

/// An option: a field that takes one of a few named values.
pub trait Choice: Copy + PartialEq + 'static {
    /// The field's name, as in configuration files and the Python API.
    const FIELD: &'static str;
    /// Every value with its name; the first is the default.
    const OPTIONS: &'static [(&'static str, Self)];

    /// The value named `name`, or an error that names the field and lists the options.
    fn parse(name: &str) -> Result<Self, Error> {
        Self::OPTIONS
            .iter()
            .find(|(k, _)| *k == name)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::OPTIONS.iter().map(|(k, _)| *k).collect();
                invalid(format!(
                    "{} must be one of {names:?}, got {name:?}",
                    Self::FIELD
                ))
            })
    }

    /// This value's name.
    fn name(self) -> &'static str {
        Self::OPTIONS
            .iter()
            .find(|(_, v)| *v == self)
            .map(|(k, _)| *k)
            .expect("every value is listed in OPTIONS")
    }

    /// The names of all values, the default first.
    fn names() -> Vec<&'static str> {
        Self::OPTIONS.iter().map(|(k, _)| *k).collect()
    }
}

impl Choice for Exploration {
    const FIELD: &'static str = "exploration";
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("episode", Exploration::Episode),
        ("step", Exploration::Step),
    ];
}

impl Choice for StepRule {
    const FIELD: &'static str = "step";
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("fisher", StepRule::Fisher), ("plain", StepRule::Plain)];
}

impl Choice for CriticKind {
    const FIELD: &'static str = "critic";
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("component", CriticKind::PerComponent),
        ("joint", CriticKind::Joint),
    ];
}

impl Choice for LearnMode {
    const FIELD: &'static str = "mode";
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("ds+rl", LearnMode::DsRl), ("rl", LearnMode::Rl)];
}

impl Choice for Stop {
    const FIELD: &'static str = "stop";
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("distance", Stop::Distance),
        ("convergence", Stop::Convergence),
    ];
}

impl Choice for Contact {
    const FIELD: &'static str = "contact";
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("slide", Contact::Slide), ("freeze", Contact::Freeze)];
}

impl Choice for Mode {
    const FIELD: &'static str = "mode";
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("ds", Mode::Ds), ("modulation", Mode::Modulation)];
}

/// Which reward a task uses: eq 16 (`reach`) or eq 33 (`forbidden`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardKind {
    Reach,
    Forbidden,
}

impl Choice for RewardKind {
    const FIELD: &'static str = "reward";
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("reach", RewardKind::Reach),
        ("forbidden", RewardKind::Forbidden),
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: Choice + std::fmt::Debug>() {
        for name in T::names() {
            assert_eq!(T::parse(name).unwrap().name(), name);
        }
        let err = T::parse("nope").unwrap_err().to_string();
        assert!(err.starts_with(T::FIELD) && err.contains("nope"), "{err}");
    }

    #[test]
    fn every_option_parses_back_to_its_name() {
        round_trip::<Exploration>();
        round_trip::<StepRule>();
        round_trip::<CriticKind>();
        round_trip::<LearnMode>();
        round_trip::<Stop>();
        round_trip::<Contact>();
        round_trip::<Mode>();
        round_trip::<RewardKind>();
    }

    #[test]
    fn the_first_option_is_the_default() {
        let d = crate::nac::NacConfig::default();
        assert_eq!(Exploration::OPTIONS[0].1, d.exploration);
        assert_eq!(StepRule::OPTIONS[0].1, d.step);
        assert_eq!(CriticKind::OPTIONS[0].1, d.critic);
        assert_eq!(LearnMode::OPTIONS[0].1, d.mode);
        assert_eq!(Stop::OPTIONS[0].1, d.stop);
    }
}
