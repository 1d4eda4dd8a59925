//! Shared test configuration.

use proptest::test_runner::{Config, RngSeed};

/// Property-test settings for CI: a fixed seed, so every run of the suite tries the same cases
/// and a failure reproduces. `PROPTEST_RNG_SEED=<u64>` and `PROPTEST_CASES=<n>` explore others
/// (failures found that way are saved in the `.proptest-regressions` files and replayed first).
pub fn fixed(cases: u32) -> Config {
    let env = Config::default();
    Config {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            env.cases
        } else {
            cases
        },
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            env.rng_seed
        } else {
            RngSeed::Fixed(0x5045_5249)
        },
        ..env
    }
}
