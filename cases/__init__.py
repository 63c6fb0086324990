"""Case files: one TOML file per bridge and analysis, read and validated in one place into the shared objects of
aero, wind and structure that both solvers take. Imports none of the solvers."""
from buffet.cases.case import BUNDLED_CASES, AnalysisSettings, Case, CaseError, load_case

__all__ = ["BUNDLED_CASES", "AnalysisSettings", "Case", "CaseError", "load_case"]
