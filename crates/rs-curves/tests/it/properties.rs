//! Property tests (proptest) of the Reeds-Shepp and Dubins queries.
