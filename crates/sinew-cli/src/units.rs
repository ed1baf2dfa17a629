//! `--units U`: the length unit of a BVH file (which carries none), in metres per unit.

use sinew::Model;

/// `m`, `cm`, `mm`, `in` (or `inch`), `cmu` (the CMU database's 1/0.45 inch) or a positive
/// number of metres per unit.
pub fn parse(s: &str) -> Result<f32, String> {
    let named = match s.trim().to_ascii_lowercase().as_str() {
        "m" | "metre" | "meter" | "metres" | "meters" => Some(1.0),
        "cm" => Some(0.01),
        "mm" => Some(0.001),
        "in" | "inch" | "inches" => Some(0.0254),
        "cmu" => Some(0.0254 / 0.45),
        _ => None,
    };
    if let Some(u) = named {
        return Ok(u);
    }
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(v),
        _ => Err(format!(
            "expected m, cm, mm, in, cmu or metres per unit (a positive number), found '{s}'"
        )),
    }
}

/// `m` with its unit set to `units` where it came from a BVH file at `path`; an error for
/// other formats, which carry their own.
pub fn apply(m: &mut Model, path: &std::path::Path, units: f32) -> anyhow::Result<()> {
    let bvh = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
    if !bvh {
        anyhow::bail!(
            "--units is for BVH files, which carry no unit; {} has its own",
            path.display()
        );
    }
    // The guess's note, replaced by what was given.
    for w in m
        .warnings
        .iter_mut()
        .filter(|w| w.starts_with("BVH has no unit"))
    {
        let height = w
            .split("skeleton is ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|h| h.parse::<f32>().ok());
        *w = match height {
            Some(h) => format!(
                "BVH has no unit: --units gives {units} m a unit: the skeleton is {h:.3} units, {:.2} m tall",
                h * units
            ),
            None => format!("BVH has no unit: --units gives {units} m a unit"),
        };
    }
    m.unit_meters = Some(units);
    Ok(())
}
