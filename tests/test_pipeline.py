"""Tests of cfs_book.pipeline: profiles, notebook sources, toc."""
import json

import pytest
import yaml

from cfs_book import pipeline


def test_every_notebook_is_a_clean_source_with_parameters_cell():
    stems = pipeline.available_notebooks()
    assert stems
    for stem in stems:
        nb = json.loads((pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text())
        code = [c for c in nb["cells"] if c["cell_type"] == "code"]
        assert not any(c.get("outputs") for c in code), f"{stem} committed with outputs"
        assert not any(c.get("execution_count") for c in code), f"{stem} committed with execution counts"
        tagged = [c for c in code if "parameters" in c.get("metadata", {}).get("tags", [])]
        assert len(tagged) == 1, f"{stem} needs exactly one cell tagged 'parameters'"
        src = "".join(tagged[0]["source"])
        assert "profile" in src and "results_dir" in src


def test_profiles_cover_every_notebook_and_name_real_parameters():
    profiles = pipeline.load_profiles()
    for stem in pipeline.available_notebooks():
        assert stem in profiles, f"profiles.yaml lacks {stem}"
        nb = json.loads((pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text())
        params_src = "".join(
            "".join(c["source"]) for c in nb["cells"]
            if "parameters" in c.get("metadata", {}).get("tags", [])
        )
        for prof in pipeline.PROFILES:
            for name in profiles[stem][prof] or {}:
                assert f"{name} =" in params_src, f"{stem}: profile {prof} sets unknown parameter {name!r}"


def test_notebook_parameters_injects_profile_and_results_dir(tmp_path):
    stem = pipeline.available_notebooks()[0]
    p = pipeline.notebook_parameters(stem, "quick", tmp_path)
    assert p["profile"] == "quick" and "results_dir" in p
    with pytest.raises(ValueError, match="profile must be one of"):
        pipeline.notebook_parameters(stem, "medium", tmp_path)
    with pytest.raises(ValueError, match="no entry for notebook"):
        pipeline.notebook_parameters("99_nothing", "quick", tmp_path)


def test_profiles_file_missing_profile_is_an_error(tmp_path):
    f = tmp_path / "profiles.yaml"
    f.write_text(yaml.safe_dump({"04_lft_modification": {"quick": {}}}))
    with pytest.raises(ValueError, match="lacks profile"):
        pipeline.load_profiles(f)


def test_toc_lists_chapters_in_order(tmp_path):
    pipeline.write_toc(tmp_path, ["04_lft_modification", "05a_sdm_coupling"])
    toc = yaml.safe_load((tmp_path / "_toc.yml").read_text())
    files = [c["file"] for part in toc["parts"] for c in part["chapters"]]
    assert files == ["chapters/04_lft_modification", "chapters/05a_sdm_coupling", "scorecard", "rerun"]


def test_every_notebook_matches_its_percent_source():
    import importlib.util
    spec = importlib.util.spec_from_file_location("nbsource", pipeline.ROOT / "tools" / "nbsource.py")
    nbsource = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(nbsource)
    for stem in pipeline.available_notebooks():
        src = pipeline.NOTEBOOKS / "src" / f"{stem}.py"
        assert src.exists(), f"{stem} has no source notebooks/src/{stem}.py"
        assert (pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text() == nbsource.render(stem), (
            f"notebooks/{stem}.ipynb is stale: run .venv/bin/python tools/nbsource.py {stem}")


def test_chapter_jobs_carry_profile_kernel_and_schedule_hint(tmp_path):
    jobs = pipeline.chapter_jobs("quick", tmp_path / "nb", tmp_path / "res")
    assert [j.stem for j in jobs] == pipeline.available_notebooks()
    for j in jobs:
        assert j.name == j.stem and j.coretype is None and j.use_cache
        assert j.parameters == pipeline.notebook_parameters(j.stem, "quick", tmp_path / "res")
        assert j.output == tmp_path / "nb" / f"{j.stem}.ipynb" and j.results == tmp_path / "res" / f"{j.stem}.json"
        assert j.cwd == pipeline.NOTEBOOKS and j.expected_seconds == pipeline.TYPICAL_SECONDS.get(j.stem, 0.0)
    other = pipeline.chapter_jobs("quick", tmp_path / "nb2", tmp_path / "res2", stems=["04_lft_modification"],
                                  coretype="Nehalem", use_cache=False)
    assert [j.name for j in other] == ["04_lft_modification@Nehalem"]
    assert other[0].coretype == "Nehalem" and not other[0].use_cache
    with pytest.raises(ValueError, match="no notebook"):
        pipeline.chapter_jobs("quick", tmp_path, tmp_path, stems=["99_nothing"])


def test_longest_chapters_are_scheduled_first():
    t = pipeline.TYPICAL_SECONDS
    assert set(t) == set(pipeline.CHAPTER_ORDER)
    assert max(t, key=t.get) == "03_identification"


def test_staging_mirrors_book_sources_and_keeps_unchanged_files(tmp_path):
    import os

    book = tmp_path / "book"
    pipeline.stage_book_sources(book)
    src_files = sorted(p.relative_to(pipeline.BOOK_SRC) for p in pipeline.BOOK_SRC.rglob("*")
                       if p.is_file() and p.relative_to(pipeline.BOOK_SRC).parts[0] not in ("_build", "chapters")
                       and "__pycache__" not in p.parts and p.name not in ("scorecard.md", "_toc.yml"))
    assert sorted(p.relative_to(book) for p in book.rglob("*") if p.is_file()) == src_files
    cfg = book / "_config.yml"
    os.utime(cfg, (1_000_000, 1_000_000))
    (book / "stale.md").write_text("removed from book/")
    (book / "chapters").mkdir()
    (book / "chapters" / "04_lft_modification.ipynb").write_text("{}")
    pipeline.stage_book_sources(book)
    assert cfg.stat().st_mtime == 1_000_000, "an unchanged source must keep its time (incremental Sphinx)"
    assert not (book / "stale.md").exists()
    assert (book / "chapters" / "04_lft_modification.ipynb").exists(), "generated files are left alone"


def test_command_line_rejects_an_unknown_chapter(capsys):
    with pytest.raises(SystemExit):
        pipeline.main(["chapter", "99_nothing"])
    assert "no notebook '99_nothing'" in capsys.readouterr().err
