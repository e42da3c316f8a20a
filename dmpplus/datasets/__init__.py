"""Datasets of demonstrations: readers that return arrays in SI-friendly units (mm, s)."""

from .uji import (
    UJI_URL,
    UNITS_PER_MM,
    UJIChecksumError,
    UJIDownloadError,
    UJIFormatError,
    UJISample,
    default_cache_dir,
    default_subset_path,
    filter_samples,
    format_uji,
    format_uji_sample,
    full_dataset_path,
    load_uji,
    parse_uji,
    read_uji,
    units_per_mm_for,
)

__all__ = [
    "UJI_URL",
    "UNITS_PER_MM",
    "UJIChecksumError",
    "UJIDownloadError",
    "UJIFormatError",
    "UJISample",
    "default_cache_dir",
    "default_subset_path",
    "filter_samples",
    "format_uji",
    "format_uji_sample",
    "full_dataset_path",
    "load_uji",
    "parse_uji",
    "read_uji",
    "units_per_mm_for",
]
