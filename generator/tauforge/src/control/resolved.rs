//! The design's inputs: the contacts, contact sets and poses of a config,
//! resolved against the model (by `tauforge::config::schema`), which is
//! all [`super::schedule`] needs to design a gain table.

use super::design::DesignOptions;
use crate::engine::contact::Contact;

/// A contact resolved against the model.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedContact {
    /// Its name.
    pub name: String,
    /// The engine's contact.
    pub contact: Contact,
    /// Sole corners (flat contacts; may be empty).
    pub corners: Vec<[f64; 3]>,
}

/// A pose resolved against the model.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedPose {
    /// Its name.
    pub name: String,
    /// Index into [`ResolvedController::sets`].
    pub set: usize,
    /// Scheduling value.
    pub schedule: f64,
    /// Joint coordinates `q[7..]`.
    pub joints: Vec<f64>,
}

/// The controller part of a config, resolved against a model.
#[derive(Clone, Debug)]
pub struct ResolvedController {
    /// Every contact.
    pub contacts: Vec<ResolvedContact>,
    /// Contact sets: name and indices into `contacts`.
    pub sets: Vec<(String, Vec<usize>)>,
    /// The poses, in config order.
    pub poses: Vec<ResolvedPose>,
    /// Design options.
    pub options: DesignOptions,
}
