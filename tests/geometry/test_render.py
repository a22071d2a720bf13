import matplotlib.image as mpimg

from aerial_print_env.geometry.render import render_chunks, render_tree


def test_pictures_are_written(dome_plan, tmp_path):
    chunks = render_chunks(dome_plan, tmp_path / "chunks.png")
    tree = render_tree(dome_plan, tmp_path / "tree.png")
    for path in (chunks, tree):
        img = mpimg.imread(path)
        assert img.shape[0] > 300 and img.shape[1] > 300
        assert img[..., :3].std() > 0.05  # not a blank canvas
