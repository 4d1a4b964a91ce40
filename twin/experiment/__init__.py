"""The experiment: run folders, runs, statistics, goal descriptions, analysis, figures, report, reproduce."""
