; expect: 3:39 duplicate predicate `CLEAR`
(define (domain blocks)
  (:predicates (on ?x ?y) (clear ?x) (CLEAR ?y)))
