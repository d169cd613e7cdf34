// The integrator's settings, override constants set per scene from
// `[render]` (src/specialise/mod.rs `overrides`). Declared whatever the scene
// holds: the host sets every one of them.

// Maximum surface interactions on a path (0xffffffff: unbounded, Russian
// roulette ends paths). Mitsuba's max_depth is this plus one.
override MAX_BOUNCES: u32 = 4294967295u;
// Shadow rays on/off (the seed's figure 1 has none).
override SHADOWS: bool = true;
// false: a diffuse hit ends the path after direct light (Whitted style).
override INDIRECT: bool = true;

// How area lights are found: LIGHT_SAMPLING_MIS, _NEE or _BSDF
// (`[render] light_sampling`; src/gpu/constants.rs).
override LIGHT_SAMPLING: u32 = 0u;
