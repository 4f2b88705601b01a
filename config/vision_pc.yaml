# vision_pc configuration (SPEC §3, §7). Every key is documented with its unit and range; unknown keys
# are rejected (vision_pc names the file, key and line). Every key is optional: the value here is the
# built-in default. Angles in degrees only where the key says _deg.
calib_file: calib/default_rig.yaml   # rig calibration (relative paths: from the working directory)
max_runtime_s: 0                     # [0, 1e7] s; stop after this long (0 = until SIGINT/SIGTERM or end of sources)
parallel_cameras: true               # segment the two cameras on two threads

sources:                             # `run` only (detect reads PNG directories from its options)
  cam1: /dev/video0                  # PNG directory (paired with cam3 by file name, paced at fps), or an OpenCV
                                     #   VideoCapture source: V4L2 device index (0) or path (/dev/videoN), video file
                                     #   (played at its own frame times), GStreamer pipeline ("... ! appsink") or URL
  cam3: /dev/video1                  # same kind as cam1 (both directories, both files, or both live)
  spool: ""                          # path: renderer output dir to follow (docs/render.md, times.csv); "" = use cam1/cam3
  stamps: source                     # source | arrival: frame time = the source's stamp (spool/PNG: times.csv, same
                                     #   clock as the neck e.g. lockstep; video file: its frame time; live device/stream:
                                     #   capture time on CLOCK_MONOTONIC) or CLOCK_MONOTONIC when the pair is read
  drop_late: false                   # spool: several frames pending -> process only the newest (the others reported)
  spool_poll_ms: 20                  # [1, 1000] ms between reads of times.csv (and the longest wait on DDS)
  pair_tolerance_ms: 40              # [0, 1000] ms; VideoCapture sources: cam1/cam3 frames whose stamps differ more
                                     #   are not a pair (reported "mismatched", skipped); spool/PNG frames pair by name
  pair_max_wait_ms: 500              # [0, 10000] ms; a frame waits at most this long (in its own stream's time) for
                                     #   the other camera's frame (a stalled camera), then it is reported and skipped
  fps: 6.0                           # [0.1, 120] Hz; requested from cameras, assumed for sources without stamps

panorama:                            # segmentation works in a low-res cylindrical panorama per camera
  width_px: 720                      # [90, 4096] columns over 360° (0.5°/column)
  step_deg: 0.5                      # [0.05, 5] deg of elevation per row
  level: 2                           # [0, 4] pyrDown steps of the omni image before unwarping (2: 640×480)

segmentation:                        # perception.md: ego-motion prediction + robust affine fit + median background
  threshold: 4.0                     # [1, 50] normalised residual (robust σ units) above which a pixel moves
  misregistration_px: 0.5            # [0, 5] panorama px; alignment tolerance in the normalisation (δ·|∇I|)
  history_frames: 8                  # [3, 15] frames in the background stack
  min_history: 3                     # [1, 15] (≤ history_frames) frames needed before a regular decision
  bootstrap: true                    # decide the third frame by three-frame differencing (labels the first two too)
  bootstrap_difference_mask: true    # the third frame's output also where it differs from both stored frames (then the same ghost/static tests; not stored)
  bootstrap_second_frame: true       # the second frame's output where it differs from the first, less the places a mover left (not stored)
  relabel_by_differencing: true      # stored t−1 also moving where it differs from both t−2 and t (a missed mover kept out of the median)
  close_px: 5                        # [1, 31] px; closing kernel (joins fragments of one object)
  open_px: 3                         # [1, 31] px; opening kernel (removes specks)
  min_area_px: 30                    # [1, 100000] panorama px; smallest region kept
  min_partner_area_px: 15            # [1, min_area_px] panorama px; smallest region kept as the stereo partner of a region of
                                     #   ≥ min_area_px in the other camera (on a still head only, not at the first frames; = min_area_px: off)
  valid_erode_px: 2                  # [0, 20] px kept away from the mirror ring's edges
  motion_levels: 3                   # [1, 6] pyramid levels of the dominant-motion fit
  motion_iterations: 4               # [1, 20] IRLS iterations per coarse level
  motion_finest_iterations: 0        # [0, 20] IRLS iterations at full panorama resolution (0: the half-resolution fit is final)
  tukey_c: 4.685                     # [1, 20] Tukey biweight constant (robust σ units)
  parallax_px: 2                     # [0, 8] px; a flagged 3x3 patch matching the background within ±this shift is static (0: off)
  illumination_window_px: 16         # [0, 64] px; window of the local gain/offset/slope lighting fit, laid every half (≤ 1: off)
  illumination_fit_sigma: 2.0        # [0.5, 10] window rms residual (robust σ units) up to which light explains a change
  illumination_region_share: 0.6     # [0.05, 1] a flagged region light explains this share of is dropped whole
  static_change_share: 0.05          # [0, 0.5] a region with fewer of its pixels changed since t−1 is static (0: off)
  stopped_mover_change_share: 0.02   # [0, 0.5] the same for a region half in t−1's output (a mover then): a turning point changes 4–5 %
  held_background_frames: 24         # [0, 255] frames; too few still samples: a pixel's last still value up to this old is its background (0: off)
  illumination_event_ratio: 3.0      # [0, 100] (0: off, else ≥ 1.5); residual σ jumping by more than this × the last frame's: lighting event, no regions that frame
  exact_when_still: true             # still head (no carry for more than max(history_frames, held_background_frames) frames): the
                                     #   stored samples are exact, so δ = 0, no parallax test, and light must keep the texture in
                                     #   place, where the background is the median of still samples (the held value and the median
                                     #   of all samples keep the tolerance); case 3 F1 0.356 -> 0.549, docs/perception.md (c3on)
  ghost_moving_now: true             # a ghost region's part where frame t differs from t−1, t−2 and the background returns to the
                                     #   mask when a piece of it (≥ min_area_px) had t−1 differ from the background too (not the frame
                                     #   an object leaves): a mover over its own stored copy; case 3 F1 0.549 -> 0.806 (c3three)
  ghost_new_edge_ratio: 2.0          # [0 or 1, 20] (0: off) a ghost region changed since t-1 holds a mover where frame t has edges
                                     #   (per axis) above this x both the background's and t-1's (3x3 max) inside it, more than 2 sigma:
                                     #   the region's part near them returns to the mask; a horizontal edge that runs on past both of the
                                     #   region's sides in the row is the revealed place's texture (case 3 0.549 -> 0.655, c3inner)
  ghost_new_edge_px: 5               # [1, 100000] px; at least this many new-edge pixels in the region
  ghost_new_edge_extent_px: 10       # [1, 1000] px; spread over at least this (their bounding box's longer side)
  ghost_new_edge_reach_px: 2         # [0, 20] px; the part kept: the region's pixels this close to a new edge (≥ min_area_px of them)

matching:                            # 1-omni ↔ 3-omni region matching
  max_gap_deg: 2.0                   # [0.1, 10] deg; centroid rays must pass within this (epipolar constraint)
  color_weight: 1.0                  # [0, 100] weight of the RGB-mean distance (pooled σ units)
  area_weight: 0.5                   # [0, 100] weight of |log(solid angle ratio)|
  max_cost: 6.0                      # [0.1, 1000] pairs costing more are not matched
  min_depth_m: 0.2                   # [0.05, 100] m; nearer is not a plausible object
  max_depth_m: 10.0                  # [0.1, 1000] m (> min_depth_m)

stereo:
  sigma_px: 0.5                      # [0.01, 10] px; pixel noise (1σ) behind sigma_depth_m of the centroid depth
  refine: true                       # full-resolution ZNCC depth inside each matched ROI (docs/perception.md)
  refine_step_deg: 0.125             # [0.01, 2] deg; ROI sample step (≈ 1 px of a 2560×1920 frame)
  refine_max_samples: 3000           # [100, 200000] template samples per ROI (the step grows beyond)
  refine_search_rel: 0.35            # [0.05, 0.9] depth hypotheses over centroid depth × (1 ± this)
  refine_hypotheses: 41              # [5, 401], odd; uniform in inverse depth
  refine_min_zncc: 0.6               # [0, 1] weaker correlation peaks keep the centroid depth
  refine_mask_dilate_px: 1           # [0, 10] panorama px of outline added to the ROI template
  refine_max_objects: 4              # [0, 100] only the nearest this many objects per frame are refined (time bound)
  surface_to_centre: 0.785           # [0, 2] centre = visible surface + this × half width behind (0: surface)
  direction: extent_centre           # centroid | extent_centre (centre of the object's vertical 3-D extent)
  floor_z_m: -1.25                   # [-10, 0] m, or none; floor height in the neck base frame (installation: the
                                     #   default robot's pivot is 1.25 m above the floor). extent_centre: an object
                                     #   whose bottom the field of view cuts in both cameras stands on it
  hidden_bottom_share: 0.25          # [0, 0.9] extent_centre: a track seen whole, later seen shorter by more than this
                                     #   share with its top in place, has its bottom hidden (furniture in front): centre =
                                     #   top − half the remembered height (0: off)
  hidden_bottom_top_tolerance_m: 0.1 # [0, 1] m; "top in place": within this of its top when last seen whole
  occluder_depth_share: 0.12         # [0, 0.9] extent_centre (needs floor_z_m, refine): a bottom edge > 0.1 m above the
                                     #   floor whose band just below (1-omni) correlates nearer than (1 − this) × the
                                     #   object's depth is an occluder's top (crate, sofa): centre = middle of top and
                                     #   floor (or top − half the remembered height) (0: off)
  cut_uncorrelated_bottom: true      # extent_centre (needs floor_z_m, refine): an extent > 0.1 m above the floor whose
                                     #   region's bottom quarter (1-omni) does not correlate while its top quarter does
                                     #   ends at that quarter's top in both cameras (the place an arm raised off its rest
                                     #   pose just left, fused below it), and no occluder is looked for below (false: off)
  top_continuation_rows: 6           # [0, 40] extent_centre: an extent > 0.1 m above the floor has each region's top
                                     #   continued upward by at most this many panorama rows over frame t's pixels that
                                     #   look like its top rows rather than the pixels beside them (an arm's shoulder end
                                     #   barely moves and is not flagged) (0: off)
  top_continuation_agree: true       # extent_centre: where a top was continued, the two cameras' tops, put at the
                                     #   object's distance, must agree in height within one panorama row there: the lower
                                     #   one is continued further, within top_continuation_rows (false: as found)
  bottom_agree: true                 # extent_centre: an extent > 0.1 m above the floor, not occluded, has its two cameras'
                                     #   bottoms, put at that end's distance, agree in height within one panorama row there:
                                     #   the lower one is raised to the higher (a region's bottom fails low: the place the
                                     #   object left fused below it) (false: as found)
  centre_between_ends: true          # extent_centre: an extent above the floor whose ends correlate at depths differing
                                     #   by > tan 15° of its height has its centre at the mean of its ends' depths, not the
                                     #   whole region's (false: the region's)

tracking:
  gate_deg: 15.0                     # [0.5, 45] deg around the predicted direction
  depth_gate_rel: 0.5                # [0.05, 5] |Δdepth| ≤ this × depth to continue a track
  velocity_alpha: 0.5                # [0.01, 1] low-pass of the angular velocity
  coast_s: 0.2                       # [0, 10] s; a missed mover stays a target candidate this long
  static_keep_s: 10.0                # [0, 600] s; a stopped object is remembered (as static) this long
  max_speed_rad_s: 3.0               # [0, 50] rad/s; gate of a track without velocity = max(gate, this × Δt)
  stop_window_s: 0.5                 # [0, 10] s; seen but not displaced this long → stopped, not a target (0: off)
  stop_angle_deg: 0.25               # [0, 10] deg; displacement below this is none
  stop_depth_rel: 0.05               # [0, 1] and depth change below this × depth

attention:                           # SPEC §3.6
  w_near: 1.0                        # [0, 10] weight of nearness
  w_motion: 0.5                      # [0, 10] weight of motion
  near_m: 0.5                        # [0, 100] m; nearness 1 at or below
  far_m: 5.0                         # [0.01, 100] m (> near_m); nearness 0 at or beyond
  motion_ref_rad_s: 0.5              # [0.001, 100] rad/s of angular speed that scores 1
  similar_margin_m: 0.3              # [0, 10] m; movers this close to the nearest one are "similar"
  hysteresis_m: 0.15                 # [0, 10] m; extra margin before the current target loses its place
  dwell_s: 1.5                       # [0.05, 60] s on one of several similar movers before alternating

dds:                                 # `run`: DDS client of neck_controller (protocol/README.md)
  domain_id: 0                       # [0, 232] Cyclone DDS domain (CYCLONEDDS_URI selects the network config)
  qos_file: ""                       # path to qos.xml; "" = PANOHEAD_QOS_FILE or the source tree's protocol/dds/qos.xml
  reply_timeout_ms: 1000             # [10, 60000] ms; a request without reply is a failure (never resent blindly)
  joint_state_max_age_ms: 200        # [1, 10000] ms; a joint state further than this from the image time is not
                                     #   used: nothing is sent for that frame (the neck's stream deadline holds it)
  reconnect_period_ms: 1000          # [10, 60000] ms; first retry after a failed/refused request (BUSY, timeout),
                                     #   doubled on each further failure up to retry_max_ms
  retry_max_ms: 5000                 # [10, 600000] ms (>= reconnect_period_ms); longest retry interval
  server_lost_ms: 1000               # [100, 60000] ms; no joint state/status this long = neck controller gone
  enable_on_start: true              # send ENABLE when the neck is DISABLED (also after a fault reset)
  home_on_start: true                # send HOME after ENABLE when the neck is not homed
  auto_reset_fault: false            # send RESET_FAULT when the neck reports FAULT (off: an operator resets it)

recording:
  detections_jsonl: ""               # path: per frame detect's JSON object + stamp_ns, pose, gaze, sent, link,
                                     #   times_ms (flushed every frame; --record overrides); "" = off
  annotated_video: ""                # path (.avi, MJPG): 1-omni panorama, moving pixels red, target id; "" = off
