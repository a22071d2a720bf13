import numpy as np
import pytest

from aerial_print_env.geometry.cost import CostModel, coefficient_of_variation, fewest_equal_chunks, leaf_counts

V = 25.24e-3


def test_fewest_equal_chunks():
    assert fewest_equal_chunks(V, [4e-3] * 8) == 7
    assert fewest_equal_chunks(1.0, [1.0, 1.0]) == 1
    assert fewest_equal_chunks(10.5, [10.0, 1.0]) == 11  # equal chunks of 10.5/11 fill both UAVs
    with pytest.raises(ValueError, match="less than"):
        fewest_equal_chunks(40e-3, [4e-3] * 8)


def test_cv_is_population_sigma_over_mean():
    assert coefficient_of_variation([1, 2, 3]) == pytest.approx(np.std([1, 2, 3]) / 2)


def test_lookahead_equals_cv_on_a_finished_tree():
    vols = np.array([3.5, 3.7, 3.6, 3.55, 3.65, 3.62, 3.62]) * 1e-3
    model = CostModel("lookahead", vols.sum(), vols.sum() / 7, 4e-3)
    assert model.score(vols, 0.0) == pytest.approx(coefficient_of_variation(vols), rel=1e-12)


def test_lookahead_scores_partial_trees_by_where_they_lead():
    model = CostModel("lookahead", V, V / 7, 4e-3)
    assert model.score([3 * V / 7, 4 * V / 7], 0.0) == pytest.approx(0.0, abs=1e-12)
    assert model.score([V / 2, V / 2], 0.0) > 0.1  # halves lead to 8 chunks, not 7
    plain = CostModel("cv", V, V / 7, 4e-3)
    assert plain.score([V / 2, V / 2], 0.0) == 0.0  # the paper's cost prefers the halves


def test_leaf_counts_respect_capacity():
    k = leaf_counts(np.array([1.2, 2.0, 9.0]), target=2.0, max_piece=4.0)
    np.testing.assert_array_equal(k, [1, 1, 5])
    k = leaf_counts(np.array([7.0]), target=7.0, max_piece=4.0)
    assert k[0] == 2


def test_weights_add():
    model = CostModel("cv", 2.0, 1.0, 4.0, weight_chunks=0.5, weight_cut_area=2.0)
    assert model.score([1.0, 1.0], cut_area=0.25) == pytest.approx(0.5 * 2 + 2.0 * 0.25)


def test_unknown_kind():
    with pytest.raises(ValueError, match="cost kind"):
        CostModel("entropy", 1.0, 1.0, 1.0)


def test_fewest_equal_chunks_with_a_chunk_size_bound():
    """A chunk bound below the tank gives more, smaller chunks; several then share one UAV's tank."""
    assert fewest_equal_chunks(V, [4e-3] * 8, max_chunk=2e-3) == 13  # 25.24 / 13 = 1.94 L, 2 per tank
    assert fewest_equal_chunks(V, [4e-3] * 8, max_chunk=4e-3) == 7  # the tank bound already holds
    assert fewest_equal_chunks(10e-3, [4e-3] * 3, max_chunk=3e-3) == 5  # 4 x 2.5 L fit one per tank: 5 x 2 L
    with pytest.raises(ValueError, match="largest chunk must hold > 0"):
        fewest_equal_chunks(V, [4e-3] * 8, max_chunk=0.0)
