"""Every real file of a corpus reads or is refused with one line: none crashes (slow; needs the corpus).

The corpus is the real instrument files of the afmformats and nanite source distributions (MIT) plus this
folder's NanoScope files; build it once with

    mkdir -p /tmp/afm_corpus && cd /tmp/afm_corpus
    pip download --no-binary :all: --no-deps afmformats nanite
    tar xzf afmformats-*.tar.gz && tar xzf nanite-*.tar.gz
    mkdir files && cp afmformats-*/tests/data/* files/ && cp -n nanite-*/tests/data/fmt-* nanite-*/examples/data/* \\
        nanite-*/docs/data/* files/ && xz -dc <tests/data>/pyfm-nanoscope-fv_*.spm.xz > files/fv.spm \\
        && cp <tests/data>/pyfm-nanoscope-fd_*.spm files/

and run ``AFM_EHD_CORPUS=/tmp/afm_corpus/files pytest -m slow tests/test_reader_corpus.py``. On afmformats 0.18.7 and
nanite 4.2.3 it holds 42 files: 26 read, 16 refused (7 without calibration, 8 with a 1- or 3-sample approach, 1
Chiaro export afmformats cannot decode).
"""
import os
import warnings
from pathlib import Path

import pytest

from afm_ehd.io import read_curves

CORPUS = os.environ.get("AFM_EHD_CORPUS")


@pytest.mark.slow
@pytest.mark.skipif(not CORPUS, reason="set AFM_EHD_CORPUS to a folder of real files (see the module docstring)")
def test_every_file_reads_or_is_refused_in_one_line():
    pytest.importorskip("afmformats")
    files = sorted(p for p in Path(CORPUS).iterdir() if p.is_file())
    assert len(files) >= 30, f"the corpus holds {len(files)} files; the issue asks for >= 30"
    read, refused = [], []
    for path in files:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                curves = read_curves(path)
        except ValueError as exc:       # UnknownFormatError, CurveDataError, UnsupportedSegmentError
            text = str(exc)
            assert "\n" not in text and "Traceback" not in text and len(text) < 600, (path.name, text)
            assert path.name in text or str(path) in text, (path.name, text)
            refused.append(path.name)
        else:
            assert len(curves) >= 1, path.name
            read.append(path.name)
    print(f"{len(files)} files: {len(read)} read, {len(refused)} refused")
    assert read and len(read) + len(refused) == len(files)
