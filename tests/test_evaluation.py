"""eval-frames: matching, pixel accuracy, the paper's count."""

import numpy as np
import pytest

from mapper.evaluation.frames import score_frame, summarize


def scene():
    truth = np.zeros((100, 100), np.uint16)
    truth[60:] = 1            # floor
    truth[:60, :40] = 10      # wall plane 0
    truth[:60, 40:] = 13      # wall plane 3
    return truth


def test_perfect_prediction_with_other_wall_ids():
    truth = scene()
    predicted = truth.copy()
    predicted[truth == 10] = 11  # the parser numbers its walls its own way
    predicted[truth == 13] = 10
    score = score_frame(predicted, truth)
    assert score.pixel_accuracy == 1.0 and score.wall_errors == 0 and score.walls_scored == 2
    assert score.matches == {"10": 11, "13": 10}


def test_one_wall_mostly_wrong_is_one_error():
    truth = scene()
    predicted = truth.copy()
    predicted[:60, 40:] = 10  # the second wall labelled as the first
    score = score_frame(predicted, truth)
    # One-to-one: predicted wall 10 goes to the larger ground-truth wall (13); wall 10 is left unmatched.
    assert score.matches == {"13": 10}
    assert score.wall_errors == 1
    assert score.pixel_accuracy == pytest.approx((4000 + 3600) / 10000)


def test_small_walls_are_not_counted_and_in_range_masks():
    truth = scene()
    truth[0, 0] = 20  # a one-pixel wall: under 2 % of the image
    predicted = scene()
    in_range = np.zeros(truth.shape, bool)
    in_range[60:] = True
    predicted[:60] = 1  # every wall wrong
    score = score_frame(predicted, truth, in_range=in_range)
    assert score.walls_scored == 2 and score.wall_errors == 2
    assert score.in_range_accuracy == 1.0 and score.pixel_accuracy == pytest.approx(0.4)
    assert score.errors_beyond_range == 2  # both walls lie beyond range (only the floor is in range)
    summary = summarize([score, score_frame(scene(), scene())])
    assert summary["fully_correct"] == 1 and summary["two_or_more"] == 1
    assert summary["wall_errors"] == 2 and summary["errors_beyond_range"] == 2
    assert summary["fully_correct_in_range"] == 2  # the first frame's errors are all beyond range
    assert summary["paper"]["fully_correct"] == 20


def test_a_wrong_wall_within_range_is_not_excused():
    truth = scene()
    predicted = scene()
    predicted[:60, 40:] = 1  # wall 13 taken for floor
    in_range = np.ones(truth.shape, bool)
    in_range[:60, :40] = False  # wall 10 lies beyond range, wall 13 within
    score = score_frame(predicted, truth, in_range=in_range)
    assert score.wall_errors == 1 and score.errors_beyond_range == 0
    assert summarize([score])["fully_correct_in_range"] == 0
    assert score_frame(predicted, truth).errors_beyond_range == 0  # no range mask: nothing is excused
