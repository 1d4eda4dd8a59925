//! Why a figure has no data.

use crate::model::design::{MapError, SweepError};
use crate::model::params::ParamError;
use crate::model::tower::TowerError;

/// Why a figure has no data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FigureError {
    /// Bad input; `fields` names what to change (`section.key` parameters or a spec field).
    #[error("{message}")]
    Input {
        message: String,
        fields: Vec<String>,
    },
    /// The inputs changed while it was computed.
    #[error("abandoned: the inputs changed")]
    Cancelled,
}

impl FigureError {
    pub(super) fn input(field: &str, message: String) -> FigureError {
        FigureError::Input {
            message: format!("{field}: {message}"),
            fields: vec![field.to_string()],
        }
    }

    /// The fields the error is about.
    pub fn fields(&self) -> &[String] {
        match self {
            FigureError::Input { fields, .. } => fields,
            FigureError::Cancelled => &[],
        }
    }
}

impl From<ParamError> for FigureError {
    fn from(e: ParamError) -> Self {
        FigureError::Input {
            fields: e.fields(),
            message: e.to_string(),
        }
    }
}

impl From<TowerError> for FigureError {
    fn from(e: TowerError) -> Self {
        FigureError::Input {
            fields: e.fields().iter().map(|s| s.to_string()).collect(),
            message: e.to_string(),
        }
    }
}

impl From<SweepError> for FigureError {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::Param(p) => p.into(),
            SweepError::Cancelled => FigureError::Cancelled,
            SweepError::Model { ref source, .. } => FigureError::Input {
                fields: source.fields().iter().map(|s| s.to_string()).collect(),
                message: e.to_string(),
            },
        }
    }
}

impl From<MapError> for FigureError {
    fn from(e: MapError) -> Self {
        match e {
            MapError::Param(p) => p.into(),
            MapError::Cancelled => FigureError::Cancelled,
            MapError::Model { ref source, .. } => FigureError::Input {
                fields: source.fields().iter().map(|s| s.to_string()).collect(),
                message: e.to_string(),
            },
        }
    }
}
