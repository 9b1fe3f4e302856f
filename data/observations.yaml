# The thesis's REPORTED OBSERVATIONS and its own prediction summaries,
# transcribed from "Slip Prediction Based on Manipulator Motion":
#   observed (Tables 5.1, 5.2): visual, from videos of the experiments (Ch. 5);
#   thesis_prediction (Tables 6.1, 6.2): what the thesis's MATLAB model
#     predicted from the measured joint logs (Ch. 6).
# These are the thesis's numbers, not ours; our logs in data/experiments/ are
# synthetic reconstructions of the motion programs.
#
# Units: times in seconds, finger gap q7 in millimetres.
# start_video_s is the "Start" column: the video time at which the motion
# starts. Every other time is relative to it (5.1), i.e. seconds since the
# start of the motion. A missing entry ("-" in the tables) is null.
#
# UD-n: linear motion with increasing frequency (5.1, 6.1), Tables 5.1, 6.1.
#   first_slide_s: [from, to], the first segment between two sightings of the
#     ball at the lowest point in which it had slipped; object_lost_s: when it
#     was lost.
#   thesis_prediction: first_slip_s, slip_within_observed, slip_at_object_loss
#     (true = "Yes", false = "No", null = "-"), comment.
# T-n: throwing motion (5.2, 6.2), Tables 5.2, 6.2.
#   outcome: the observation (loss, small slip, medium slip, large slip).
#   thesis_prediction: slip_predicted, comment.
units:
  time: s
  finger_gap: mm

experiments:
  UD-1:
    motion: linear
    start_video_s: 47.91
    finger_gap_mm: 48.75
    first_slide_s: [5.60, 7.00]
    object_lost_s: 9.45
    thesis_prediction: {first_slip_s: 4.23, slip_within_observed: true, slip_at_object_loss: true,
                        comment: Many predictions before observed}
  UD-2:
    motion: linear
    start_video_s: 24.62
    finger_gap_mm: 45.70
    first_slide_s: null
    object_lost_s: null
    thesis_prediction: {first_slip_s: 10.91, slip_within_observed: null, slip_at_object_loss: null,
                        comment: 'Predicted, but not observed'}
  UD-3:
    motion: linear
    start_video_s: 15.28
    finger_gap_mm: 45.70
    first_slide_s: [10.72, 11.35]
    object_lost_s: 11.91
    thesis_prediction: {first_slip_s: 10.58, slip_within_observed: true, slip_at_object_loss: true,
                        comment: null}
  UD-4:
    motion: linear
    start_video_s: 16.92
    finger_gap_mm: 45.70
    first_slide_s: [11.58, 12.35]
    object_lost_s: null
    thesis_prediction: {first_slip_s: null, slip_within_observed: false, slip_at_object_loss: null,
                        comment: 'Observed, but not predicted'}
  UD-5:
    motion: linear
    start_video_s: 14.21
    finger_gap_mm: 45.70
    first_slide_s: [10.85, 11.41]
    object_lost_s: 11.98
    thesis_prediction: {first_slip_s: 11.23, slip_within_observed: true, slip_at_object_loss: true,
                        comment: Predicted within observed}
  UD-6:
    motion: linear
    start_video_s: 18.49
    finger_gap_mm: 47.65
    first_slide_s: [8.98, 9.80]
    object_lost_s: 10.95
    thesis_prediction: {first_slip_s: 4.42, slip_within_observed: true, slip_at_object_loss: true,
                        comment: Many predictions before observed}
  UD-7:
    motion: linear
    start_video_s: 16.39
    finger_gap_mm: 47.65
    first_slide_s: [10.80, 11.41]
    object_lost_s: 11.89
    thesis_prediction: {first_slip_s: 10.24, slip_within_observed: true, slip_at_object_loss: true,
                        comment: null}
  UD-8:
    motion: linear
    start_video_s: 12.88
    finger_gap_mm: 47.65
    first_slide_s: [10.25, 12.08]
    object_lost_s: null
    thesis_prediction: {first_slip_s: 10.06, slip_within_observed: true, slip_at_object_loss: null,
                        comment: null}
  UD-9:
    motion: linear
    start_video_s: 15.22
    finger_gap_mm: 47.65
    first_slide_s: [9.03, 9.85]
    object_lost_s: 10.44
    thesis_prediction: {first_slip_s: 7.74, slip_within_observed: true, slip_at_object_loss: true,
                        comment: null}
  UD-10:
    motion: linear
    start_video_s: 17.45
    finger_gap_mm: 43.65
    first_slide_s: null
    object_lost_s: null
    thesis_prediction: {first_slip_s: null, slip_within_observed: null, slip_at_object_loss: null,
                        comment: 'No prediction, no observation'}
  UD-11:
    motion: linear
    start_video_s: 12.55
    finger_gap_mm: 43.65
    first_slide_s: null
    object_lost_s: null
    thesis_prediction: {first_slip_s: null, slip_within_observed: null, slip_at_object_loss: null,
                        comment: 'No prediction, no observation'}
  UD-12:
    motion: linear
    start_video_s: 13.25
    finger_gap_mm: 43.65
    first_slide_s: null
    object_lost_s: null
    thesis_prediction: {first_slip_s: null, slip_within_observed: null, slip_at_object_loss: null,
                        comment: 'No prediction, no observation'}

  T-1:
    motion: throw
    start_video_s: 44.81
    finger_gap_mm: 48.70
    outcome: loss
    thesis_prediction: {slip_predicted: true, comment: Predicted too early}
  T-2:
    motion: throw
    start_video_s: 7.44
    finger_gap_mm: 48.70
    outcome: loss
    thesis_prediction: {slip_predicted: true, comment: Many predictions}
  T-3:
    motion: throw
    start_video_s: 10.01
    finger_gap_mm: 46.65
    outcome: loss
    thesis_prediction: {slip_predicted: true, comment: Single prediction}
  T-4:
    motion: throw
    start_video_s: 7.60
    finger_gap_mm: 46.65
    outcome: small slip
    # Table 6.2 lists this observation as plain "Slip"; Table 5.2 says "Small slip".
    thesis_prediction: {slip_predicted: false, comment: Not close to limit}
  T-5:
    motion: throw
    start_video_s: 6.44
    finger_gap_mm: 46.65
    outcome: loss
    thesis_prediction: {slip_predicted: true, comment: Single prediction}
  T-6:
    motion: throw
    start_video_s: 6.68
    finger_gap_mm: 44.65
    outcome: small slip
    thesis_prediction: {slip_predicted: false, comment: Not close to limit}
  T-7:
    motion: throw
    start_video_s: 5.47
    finger_gap_mm: 44.65
    outcome: medium slip
    thesis_prediction: {slip_predicted: false, comment: Close to limit}
  T-8:
    motion: throw
    start_video_s: 6.31
    finger_gap_mm: 44.65
    outcome: large slip
    thesis_prediction: {slip_predicted: false, comment: Very close to limit}
