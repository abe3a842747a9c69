"""What drake_ff writes: result files (atomically), plots, animations."""
