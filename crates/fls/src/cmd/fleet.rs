//! The flags of several FLSs: `fls illuminate --fls K` (flown by `fls_lab`) and the separation
//! rules `fls fly` checks with several vehicles.

use fls_mopl::fleet::SeparationRules;

// The separation rules of several FLSs (`fls illuminate --fls K`, `fls fly` with several
// vehicles), checked over the whole timed plan before anything flies.
#[derive(clap::Args, Debug, Clone)]
pub struct SeparationArgs {
    /// Several FLSs: closest two may come, centre to centre, m (the 153 g FLS: 0.25).
    #[arg(long, default_value_t = 0.25, value_name = "M", allow_negative_numbers = true)]
    pub min_separation: f64,
    /// Several FLSs: radius of the downwash cylinder below each FLS, m (docs/notes/multi-fls.md).
    #[arg(long, default_value_t = 0.15, value_name = "M", allow_negative_numbers = true)]
    pub downwash_radius: f64,
    /// Several FLSs: depth of the downwash cylinder below each FLS, m.
    #[arg(long, default_value_t = 0.5, value_name = "M", allow_negative_numbers = true)]
    pub downwash_depth: f64,
}

impl SeparationArgs {
    /// The rules as the planner checks them.
    pub fn rules(&self) -> SeparationRules {
        SeparationRules {
            min_separation_m: self.min_separation,
            downwash_radius_m: self.downwash_radius,
            downwash_depth_m: self.downwash_depth,
        }
    }
}

// The multi-FLS options of `fls illuminate` and `fls plan`.
#[derive(clap::Args, Debug, Clone)]
pub struct FleetArgs {
    /// FLSs per drawing, 1–4: K ≥ 2 shares its lit strokes among K FLSs on one clock, each in
    /// `<drawing>/fls-<i>/` (docs/notes/multi-fls.md).
    /// `auto` (fls illuminate): the fewest FLSs whose flights each fit one battery pack.
    #[arg(long = "fls", default_value = "1", value_name = "K|auto")]
    pub fls: fls_lab::FlsCount,
    #[command(flatten)]
    pub separation: SeparationArgs,
    /// With --fls K ≥ 2: draw each FLS's light in its own colour in the long exposure.
    #[arg(long)]
    pub colour_per_fls: bool,
}

impl FleetArgs {
    /// The request these flags make.
    pub fn request(&self) -> fls_lab::FleetRequest {
        fls_lab::FleetRequest {
            fls: self.fls.0.unwrap_or(1),
            auto: self.fls.0.is_none(),
            rules: self.separation.rules(),
            colour_per_fls: self.colour_per_fls,
        }
    }
}
