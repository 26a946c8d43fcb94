"""Batch inspections: many sites or line slices from one YAML file.

Jobs run on a local process pool or a Dask cluster (:mod:`.executors`); each job plans
in a worker and returns its mission files as bytes, so the client alone writes the
output folder (atomically, job by job) and a remote cluster needs no shared disk.
"""

from gcs_planner.batch.run import run_batch
from gcs_planner.batch.spec import BatchJob, BatchSpec, JobResult, load_batch

__all__ = ["BatchJob", "BatchSpec", "JobResult", "load_batch", "run_batch"]
