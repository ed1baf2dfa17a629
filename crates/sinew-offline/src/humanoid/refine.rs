//! Names refine the structure: inside each region the structure found (a leg, an arm, the
//! neck and head, the spine), a bone whose name says it fills a slot takes that slot where
//! it is the only one so named there; names outside their region, or several in one, are
//! left alone (and noted). A limb whose names would put its bones out of chain order
//! (a hand above its forearm) keeps the structure's bones.

use sinew::model::Model;

use super::structure::Body;
use super::{Found, Humanoid, SLOTS, canonical};

/// The bones of `body`'s region for `slot`: where a bone named for that slot may be
/// (`children` of each bone).
fn region(children: &[Vec<usize>], body: &Body, slot: &str) -> Vec<usize> {
    let subtree = |root: usize| -> Vec<usize> {
        let mut out = vec![root];
        let mut k = 0;
        while k < out.len() {
            out.extend(children[out[k]].iter().copied());
            k += 1;
        }
        out
    };
    let side = if slot.ends_with("_l") { 0 } else { 1 };
    match slot {
        "hips" => vec![body.hips],
        "spine" | "chest" => body.torso[1..].to_vec(),
        "neck" | "head" => body.head_root.map(subtree).unwrap_or_default(),
        s if s.contains("leg") || s.starts_with("foot") || s.starts_with("toe") => {
            subtree(body.legs[side].root)
        }
        _ => subtree(body.arms[side].root),
    }
}

/// Where a bone of each slot's name is the only one in its region, it takes the slot.
pub(super) fn by_names(m: &Model, body: &Body, h: &mut Humanoid) {
    // Skin joints only (glTF mesh nodes are often named like the joints they hang from).
    let joint = |b: usize| m.skins.is_empty() || m.skins.iter().any(|s| s.joints.contains(&b));
    let names: Vec<Option<&'static str>> = (m.skeleton.names.iter().enumerate())
        .map(|(b, n)| canonical(n).filter(|_| joint(b)))
        .collect();
    let mut children = vec![Vec::new(); names.len()];
    for (b, p) in m.skeleton.parents.iter().enumerate() {
        if let Some(p) = *p {
            children[p].push(b);
        }
    }
    for slot in SLOTS {
        if slot == "hips" {
            // The hips are where the legs and the spine part: structure decides.
            continue;
        }
        let named: Vec<usize> = (0..names.len())
            .filter(|&b| names[b] == Some(slot))
            .collect();
        if named.is_empty() {
            continue;
        }
        let region = region(&children, body, slot);
        let inside: Vec<usize> = named
            .iter()
            .copied()
            .filter(|b| region.contains(b))
            .collect();
        match inside.as_slice() {
            [one] => {
                if h.bone(slot) != Some(*one) {
                    h.set(slot, *one, Found::Name);
                }
            }
            [] => {}
            many => h.notes.push(format!(
                "{} bones are named as {slot} ({}): the structure's choice is kept",
                many.len(),
                many.iter()
                    .map(|&b| m.skeleton.names[b].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

/// The slots of each limb, from the body out.
const CHAINS: [(&str, [&str; 4]); 4] = [
    (
        "left leg",
        ["upper_leg_l", "lower_leg_l", "foot_l", "toe_l"],
    ),
    (
        "right leg",
        ["upper_leg_r", "lower_leg_r", "foot_r", "toe_r"],
    ),
    (
        "left arm",
        ["shoulder_l", "upper_arm_l", "lower_arm_l", "hand_l"],
    ),
    (
        "right arm",
        ["shoulder_r", "upper_arm_r", "lower_arm_r", "hand_r"],
    ),
];

/// Limbs whose bones (after names) are not each below the one before are put back to
/// `structure`'s bones, with a note.
pub(super) fn keep_chain_order(m: &Model, structure: &Humanoid, h: &mut Humanoid) {
    let below = |a: usize, mut b: usize| {
        let mut steps = 0;
        while let Some(p) = m.skeleton.parents[b] {
            if p == a {
                return true;
            }
            b = p;
            steps += 1;
            if steps > super::MAX_DEPTH {
                return false;
            }
        }
        false
    };
    for (limb, chain) in CHAINS {
        let bones: Vec<usize> = chain.iter().filter_map(|s| h.bone(s)).collect();
        if bones.windows(2).all(|w| below(w[0], w[1])) {
            continue;
        }
        for slot in chain {
            h.bones.retain(|b| b.slot != slot);
            if let Some(b) = structure.bones.iter().find(|b| b.slot == slot) {
                h.set(slot, b.bone, b.found);
            }
        }
        h.notes.push(format!(
            "the names along the {limb} are out of chain order: the structure's bones are kept"
        ));
    }
}
