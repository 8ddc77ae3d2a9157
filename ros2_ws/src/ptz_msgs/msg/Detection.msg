# One image-plane detection of a person (part of a DetectionArray).
# Pixel coordinates of the detection's reference point (centre of the person's visible body), px.
float64 u_px
float64 v_px
# 2x2 pixel measurement covariance, row-major [uu, uv, vu, vv], px^2. Must be symmetric positive definite.
float64[4] covariance_px2
# Apparent height and width of the person in the image, px (0 when unknown).
float64 height_px
float64 width_px
# Detector confidence in [0, 1].
float32 confidence
# Ground-truth target id, filled only by the simulator for evaluation; empty on a real network.
# Consumers other than evaluation must not use it.
string ground_truth_id
