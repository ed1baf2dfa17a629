//! Humanoid bone names: the built-in table that refines the structural recognition
//! ([`super::recognise`]), across the common schemes — Mixamo (`mixamorig:LeftUpLeg`), the
//! Unreal mannequin (`thigh_l`, `upperarm_r`), Blender Rigify / `.L` `.R` (`UpperArm.L`),
//! CMU / BVH (`LeftUpLeg`, `RightForeArm`, `LeftHip`, `LeftCollar`), Reallusion Character
//! Creator (`CC_Base_L_Thigh`), CesiumMan (`leg_joint_L_1`) and names like the Fox's
//! (`b_LeftLeg01_015`).

/// The canonical humanoid name of `name` (`"hips"`, `"upper_leg_l"`, …), or `None`.
pub fn canonical(name: &str) -> Option<&'static str> {
    let words = words(name);
    let side = side_of(&words);
    let (numbered, joined) = core_name(&words);
    if let Some(found) = cesium_man(&numbered, side) {
        return found;
    }
    if let Some((_, l, r)) = PAIRED
        .iter()
        .find(|(names, ..)| names.contains(&joined.as_str()))
    {
        return pick(side, l, r);
    }
    if side.is_some() {
        return None;
    }
    SINGLE
        .iter()
        .find(|(names, _)| names.contains(&joined.as_str()))
        .map(|(_, c)| *c)
}

/// Words that name no joint: sides and the schemes' prefixes.
const SKIP: [&str; 13] = [
    "l",
    "r",
    "left",
    "right",
    "mixamorig",
    "b",
    "def",
    "bip01",
    "bip001",
    "skeleton",
    "org",
    "cc",
    "base",
];

/// Names of the joints that come in pairs, with their left and right canonical names.
const PAIRED: &[(&[&str], &str, &str)] = &[
    (
        &["upleg", "upperleg", "thigh", "leg01", "upperleg01"],
        "upper_leg_l",
        "upper_leg_r",
    ),
    (
        &["leg", "lowerleg", "shin", "calf", "leg02", "knee"],
        "lower_leg_l",
        "lower_leg_r",
    ),
    (&["foot", "foot01", "ankle"], "foot_l", "foot_r"),
    (
        &["toebase", "toe", "toes", "foot02", "ball"],
        "toe_l",
        "toe_r",
    ),
    (
        &["shoulder", "clavicle", "collar"],
        "shoulder_l",
        "shoulder_r",
    ),
    (&["arm", "upperarm", "uparm"], "upper_arm_l", "upper_arm_r"),
    (
        &["forearm", "lowerarm", "elbow"],
        "lower_arm_l",
        "lower_arm_r",
    ),
    (&["hand", "wrist"], "hand_l", "hand_r"),
];

/// Names of the joints on the middle line, with their canonical names.
const SINGLE: &[(&[&str], &str)] = &[
    (&["hips", "hip", "pelvis"], "hips"),
    (&["spine", "spine01", "abdomen", "spine0"], "spine"),
    (
        &[
            "chest",
            "spine1",
            "spine02",
            "spine2",
            "upperchest",
            "torso",
        ],
        "chest",
    ),
    (&["neck", "neck01", "neck1"], "neck"),
    (&["head"], "head"),
];

/// The side a name's words give: `'l'`, `'r'` or none.
fn side_of(words: &[String]) -> Option<char> {
    if words.iter().any(|w| w == "l" || w == "left") {
        Some('l')
    } else if words.iter().any(|w| w == "r" || w == "right") {
        Some('r')
    } else {
        None
    }
}

/// The words that name the joint, joined: with every number, and without a trailing one.
fn core_name(words: &[String]) -> (String, String) {
    let core: Vec<&str> = words
        .iter()
        .map(String::as_str)
        .filter(|w| !SKIP.contains(w))
        .collect();
    // Trailing node numbers (`_015`) are not part of the name; numbers inside are.
    let numbered = core.join("");
    let joined = if core.len() > 1
        && core
            .last()
            .is_some_and(|w| w.chars().all(|c| c.is_ascii_digit()))
    {
        core[..core.len() - 1].join("")
    } else {
        numbered.clone()
    };
    (numbered, joined)
}

/// The name for `side`: `l` or `r` (none without a side).
fn pick(side: Option<char>, l: &'static str, r: &'static str) -> Option<&'static str> {
    match side {
        Some('l') => Some(l),
        Some('r') => Some(r),
        _ => None,
    }
}

/// CesiumMan's numbered joints: `Some` of the answer when `numbered` is one.
fn cesium_man(numbered: &str, side: Option<char>) -> Option<Option<&'static str>> {
    // CesiumMan: leg_joint_L_1..5, torso_joint_1..3, neck_joint_1..2, and arms numbered
    // from the shoulder on the right (arm_joint_R, _R__2_, _R__3_) but from the hand on the
    // left (arm_joint_L__4_ is the upper arm, _L__3_ the forearm, _L__2_ the hand).
    match (numbered, side) {
        ("armjoint4", Some('l')) => return Some(Some("upper_arm_l")),
        ("armjoint3", Some('l')) => return Some(Some("lower_arm_l")),
        ("armjoint2", Some('l')) => return Some(Some("hand_l")),
        _ => {}
    }
    let found = match numbered {
        "legjoint1" => pick(side, "upper_leg_l", "upper_leg_r"),
        "legjoint2" => pick(side, "lower_leg_l", "lower_leg_r"),
        "legjoint3" => pick(side, "foot_l", "foot_r"),
        "legjoint5" => pick(side, "toe_l", "toe_r"),
        "armjoint" => pick(side, "upper_arm_l", "upper_arm_r"),
        "armjoint2" => pick(side, "lower_arm_l", "lower_arm_r"),
        "armjoint3" | "armjoint4" => pick(side, "hand_l", "hand_r"),
        "torsojoint1" => Some("hips"),
        "torsojoint2" => Some("spine"),
        "torsojoint3" => Some("chest"),
        "neckjoint1" => Some("neck"),
        "neckjoint2" => Some("head"),
        _ => return None,
    };
    Some(found)
}

/// Lower-case words of a name: split at separators, case changes and letter/digit edges.
fn words(name: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let mut prev: Option<char> = None;
    for c in name.chars() {
        let boundary = match prev {
            _ if !c.is_alphanumeric() => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                prev = None;
                continue;
            }
            Some(p) => {
                (p.is_lowercase() && c.is_uppercase()) || (p.is_ascii_digit() != c.is_ascii_digit())
            }
            None => false,
        };
        if boundary && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        cur.extend(c.to_lowercase());
        prev = Some(c);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::canonical;

    #[test]
    fn the_common_schemes_meet_on_one_name() {
        for (names, want) in [
            (
                &[
                    "mixamorig:LeftUpLeg",
                    "thigh_l",
                    "UpperLeg.L",
                    "LeftUpLeg",
                    "leg_joint_L_1",
                    "b_LeftLeg01_015",
                ][..],
                "upper_leg_l",
            ),
            (
                &[
                    "mixamorig:RightForeArm",
                    "lowerarm_r",
                    "LowerArm.R",
                    "RightForeArm",
                    "Skeleton_arm_joint_R__2_",
                    "b_RightForeArm_07",
                ][..],
                "lower_arm_r",
            ),
            (
                &[
                    "mixamorig:Hips",
                    "pelvis",
                    "Hips",
                    "Skeleton_torso_joint_1",
                    "b_Hip_01",
                ][..],
                "hips",
            ),
            (
                &[
                    "mixamorig:Head",
                    "head",
                    "Head",
                    "Skeleton_neck_joint_2",
                    "b_Head_05",
                ][..],
                "head",
            ),
        ] {
            for n in names {
                assert_eq!(canonical(n), Some(want), "{n}");
            }
        }
        assert_eq!(canonical("b_Tail01_012"), None);
        assert_eq!(canonical("bone7"), None);
    }
}
