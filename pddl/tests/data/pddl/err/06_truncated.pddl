; expect: 6:41 found end of input
(define (domain blocks)
  (:predicates (on ?x ?y) (clear ?x))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear