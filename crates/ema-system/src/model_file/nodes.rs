//! The nodes of a model file: the airframe's, and those each part declares.

use super::parts::{PartKind, PartSpec};

/// The name of the airframe's node in connections.
pub const GROUND: &str = "ground";

/// The nodes a part declares.
pub(super) fn node_names(part: &PartSpec) -> Vec<String> {
    let scoped = |local: &str| {
        if part.name.is_empty() {
            local.to_owned()
        } else {
            format!("{}.{local}", part.name)
        }
    };
    match &part.kind {
        PartKind::Mass { .. } => vec![part.name.clone()],
        PartKind::DriveChain { surface, .. } => {
            let mut nodes = vec![scoped("housing"), scoped("nut"), scoped("rod")];
            if surface.is_none() {
                nodes.push(scoped("surface"));
            }
            nodes
        }
        _ => Vec::new(),
    }
}
