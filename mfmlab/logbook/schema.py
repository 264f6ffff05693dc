"""The logbook's tables, as SQLAlchemy Core metadata (one definition for SQLite and PostgreSQL).

Schema history (``meta.schema_version``; migrations live in :mod:`mfmlab.logbook.migrations`):

v1
    ``meta``, ``sessions``, ``runs`` (loading condition stored on the run, kinds decay /
    regular / irregular only, no return period), ``raw_files``.
v2 (current)
    adds ``configurations`` (loading condition, draft, GM, ballast) referenced by
    ``runs.configuration_id``; runs gain ``return_period_yr``, ``n_frames``, ``missing_frames``, ``duration_s``,
    the ``rig`` kind and rig columns (``rig_program``, ``rig_url``, ``rig_firmware``), and a
    ``results`` table caches derived results by (raw hash, code version, name, parameters).

Units are in the column names: ``_m`` metres, ``_s`` seconds, ``_hz`` hertz, ``_kg`` kilograms,
``_yr`` years. Times are ISO-8601 UTC strings so both back ends store them identically.
"""
from __future__ import annotations

from sqlalchemy import (
    CheckConstraint,
    Column,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
)

__all__ = ["SCHEMA_VERSION", "KINDS", "LOADING_CONDITIONS", "HEADINGS", "STATUSES", "metadata_v1", "metadata_v2"]

SCHEMA_VERSION = 2
KINDS = ("decay", "regular", "irregular", "rig")
KINDS_V1 = ("decay", "regular", "irregular")
LOADING_CONDITIONS = ("LC0", "LC1", "LC2")  # thesis §9: light ship, + ballast, full ship
HEADINGS = ("DIR1", "DIR2", "DIR3")  # thesis §9: starboard to waves, 30 deg off bow, bow to waves
STATUSES = ("ok", "rejected")


def _in(column: str, values: tuple[str, ...]) -> str:
    return f"{column} IN ({', '.join(repr(v) for v in values)})"


def _meta(md: MetaData) -> Table:
    return Table("meta", md, Column("key", String(64), primary_key=True), Column("value", Text, nullable=False))


def _sessions(md: MetaData) -> Table:
    return Table(
        "sessions", md,
        Column("id", Integer, primary_key=True, autoincrement=True),
        Column("date", String(10), nullable=False),  # YYYY-MM-DD
        Column("operator", String(200), nullable=False),
        Column("tank", String(200), nullable=False),
        Column("notes", Text, nullable=False, server_default=""),
        Column("created_at", String(32), nullable=False),
    )


def _raw_files(md: MetaData) -> Table:
    return Table(
        "raw_files", md,
        Column("sha256", String(64), primary_key=True),
        Column("size_bytes", Integer, nullable=False),
        Column("stored_at", String(32), nullable=False),
    )


def metadata_v1() -> MetaData:
    """Schema version 1 (kept so the test suite can build an old logbook and migrate it)."""
    md = MetaData()
    _meta(md), _sessions(md), _raw_files(md)
    Table(
        "runs", md,
        Column("id", Integer, primary_key=True, autoincrement=True),
        Column("session_id", Integer, ForeignKey("sessions.id"), nullable=False),
        Column("kind", String(16), nullable=False),
        Column("heading", String(8)),
        Column("lc", String(8), nullable=False),
        Column("wave_height_m", Float),
        Column("wave_period_s", Float),
        Column("repeat", Integer, nullable=False, server_default="1"),
        Column("status", String(16), nullable=False, server_default="ok"),
        Column("reject_reason", Text),
        Column("raw_sha256", String(64), ForeignKey("raw_files.sha256"), nullable=False, unique=True),
        Column("sample_rate_hz", Float, nullable=False),
        Column("original_name", Text, nullable=False),
        Column("imported_at", String(32), nullable=False),
        Column("notes", Text, nullable=False, server_default=""),
        CheckConstraint(_in("kind", KINDS_V1), name="ck_runs_kind"),
        CheckConstraint(_in("status", STATUSES), name="ck_runs_status"),
    )
    return md


def metadata_v2() -> MetaData:
    """Schema version 2, the current one."""
    md = MetaData()
    _meta(md), _sessions(md), _raw_files(md)
    Table(
        "configurations", md,
        Column("id", Integer, primary_key=True, autoincrement=True),
        Column("lc", String(8), nullable=False),
        Column("draft_m", Float),
        Column("gm_m", Float),
        Column("ballast_kg", Float),
        Column("notes", Text, nullable=False, server_default=""),
        CheckConstraint(_in("lc", LOADING_CONDITIONS), name="ck_configurations_lc"),
    )
    Table(
        "runs", md,
        Column("id", Integer, primary_key=True, autoincrement=True),
        Column("session_id", Integer, ForeignKey("sessions.id"), nullable=False),
        Column("kind", String(16), nullable=False),
        Column("heading", String(8)),
        Column("configuration_id", Integer, ForeignKey("configurations.id")),
        Column("wave_height_m", Float),  # H (regular) or Hs (irregular)
        Column("wave_period_s", Float),  # T (regular) or Tp (irregular)
        Column("return_period_yr", Float),
        Column("repeat", Integer, nullable=False, server_default="1"),
        Column("status", String(16), nullable=False, server_default="ok"),
        Column("reject_reason", Text),
        Column("raw_sha256", String(64), ForeignKey("raw_files.sha256"), nullable=False, unique=True),
        Column("sample_rate_hz", Float, nullable=False),
        Column("n_frames", Integer),
        Column("missing_frames", Integer),  # frames without data (QTM lost frames), never dropped
        Column("duration_s", Float),
        Column("original_name", Text, nullable=False),
        Column("imported_at", String(32), nullable=False),
        Column("notes", Text, nullable=False, server_default=""),
        Column("rig_program", Integer),
        Column("rig_url", Text),
        Column("rig_firmware", Text),
        CheckConstraint(_in("kind", KINDS), name="ck_runs_kind"),
        CheckConstraint(_in("status", STATUSES), name="ck_runs_status"),
        CheckConstraint("status = 'ok' OR reject_reason IS NOT NULL", name="ck_runs_reason"),
    )
    Table(
        "results", md,
        Column("id", Integer, primary_key=True, autoincrement=True),
        Column("raw_sha256", String(64), ForeignKey("raw_files.sha256"), nullable=False),
        Column("code_version", String(64), nullable=False),
        Column("name", String(200), nullable=False),
        Column("params_json", Text, nullable=False),
        Column("value_json", Text, nullable=False),
        Column("created_at", String(32), nullable=False),
        UniqueConstraint("raw_sha256", "code_version", "name", "params_json", name="uq_results_key"),
    )
    return md
