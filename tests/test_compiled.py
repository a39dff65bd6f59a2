"""Where compiled kernels are cached: by a hash of the package's sources."""

from runner_drake.core import compiled as c


def test_the_cache_follows_every_source_file(tmp_path):
    """An edit anywhere in the package (here a callee in another module)
    moves the cache directory, so no kernel keeps a callee's old code."""
    (tmp_path / "core").mkdir()
    (tmp_path / "core" / "rule.py").write_text("def f(x):\n    return x\n")
    (tmp_path / "caller.py").write_text("from core.rule import f\n")
    before = c.source_hash(tmp_path)
    assert c.source_hash(tmp_path) == before
    (tmp_path / "core" / "rule.py").write_text("def f(x):\n    return 2 * x\n")
    assert c.source_hash(tmp_path) != before
    # A renamed file with the same content is another source too.
    (tmp_path / "core" / "rule.py").rename(tmp_path / "core" / "other.py")
    assert len({before, c.source_hash(tmp_path)}) == 2


def test_the_package_caches_under_its_own_hash():
    assert c.CACHE_DIR.name == c.source_hash()
    assert c.CACHE_DIR.is_dir()


def test_compiling_leaves_numba_s_own_setting_alone():
    import numba
    before = numba.config.CACHE_DIR

    def add(a, b):
        return a + b

    assert c.compiled(add)(2, 3) == 5
    assert numba.config.CACHE_DIR == before
