; expect: 3:17 expected a predicate name, found `on@top`
(define (domain blocks)
  (:predicates (on@top ?x) (clear ?x)))
