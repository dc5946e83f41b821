"""The foundation every stage stands on: the error hierarchy, frame statuses, the
package's files (models, experiments, data) and the parameters with provenance.
Imports nothing else of mjfinger."""
