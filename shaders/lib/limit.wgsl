// The device's loop limit, detected.

#import scene

// Whether the device's loop limit has been reached. llvmpipe (Mesa's
// lavapipe) ends every loop of a SIMD group silently once the group has
// taken 65,535 loop back-edges in a dispatch, one budget shared by all
// loops (LP_MAX_TGSI_LOOP_ITERATIONS in gallivm's lp_bld_limits.h); past it
// each loop runs at most one iteration, so a BVH traversal in flight returns
// a false miss and a leaf loop stops early. This loop needs one back-edge
// to reach its second iteration: it gets there only while the budget lasts.
// The budget never comes back within a dispatch, so a sample that ends with
// this false had every one of its loops run to completion.
fn loop_limit_reached() -> bool {
    var i = 0u;
    loop {
        i += 1u;
        if i >= frame.limit_probe {
            break;
        }
    }
    return i < frame.limit_probe;
}
