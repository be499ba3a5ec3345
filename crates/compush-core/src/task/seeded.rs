//! The seeded random streams: one independent ChaCha8 stream per noise source of an episode.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// RNG stream ids: one independent ChaCha8 stream per noise source, all from the episode seed,
/// so that switching one model off leaves the others' draws unchanged.
pub mod streams {
    /// The per-episode CoM draw.
    pub const COM: u64 = 1;
    /// Physics-side noise (per-episode friction variation).
    pub const PHYSICS: u64 = 2;
    /// Motion-capture measurement noise.
    pub const MOCAP_NOISE: u64 = 3;
    /// Motion-capture occlusion chain.
    pub const OCCLUSION: u64 = 4;
    /// Wheel slip events.
    pub const SLIP: u64 = 5;
    /// The floor's μ map (`floor.mu_map`), drawn at reset.
    pub const FLOOR: u64 = 6;
}

/// The stream `id` of `seed`.
pub fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(id);
    rng
}
